"""Make the README's picture (docs/images/video-frame.png) again: the frame at t = 14 s of
`modbot video walker.json`, the six-module walker shipped next to this script.

    python examples/readme_picture.py                       # -> docs/images/video-frame.png
    python examples/readme_picture.py --at 1.0 --size 320x240 --out frame.png

The same with the command line, from this folder:
    modbot video walker.json -o walker.mp4 --seconds 14.1   # then take frame 420 (14 s x 30 fps)

Needs the video extra (MP4 through PyAV): pip install -e ".[video]" (included in dev).
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

import modbot

HERE = Path(__file__).resolve().parent
FPS = 30


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--at", type=float, default=14.0, help="time of the frame, s (default 14)")
    parser.add_argument("--size", default="640x480", help="WIDTHxHEIGHT (default 640x480)")
    parser.add_argument("--out", type=Path, default=HERE.parent / "docs" / "images" / "video-frame.png")
    args = parser.parse_args()
    width, height = (int(v) for v in args.size.split("x"))
    out = args.out.resolve()
    os.chdir(HERE)  # the video's caption names the genome file as given: "genome file walker.json"
    robot = modbot.load_robot("walker.json")
    with tempfile.TemporaryDirectory() as tmp:
        video = robot.video(Path(tmp) / "walker.mp4", seconds=args.at + 2 / FPS, fps=FPS, size=(width, height))
        frame = _frame(video, round(args.at * FPS))
    frame.save(out)
    print(f"wrote {out}: {robot.source} at t = {args.at:g} s")


def _frame(video: Path, index: int):  # type: ignore[no-untyped-def]
    """Frame `index` of an MP4 as a PIL image."""
    import av

    with av.open(str(video)) as container:
        for k, frame in enumerate(container.decode(video=0)):
            if k == index:
                return frame.to_image()
    raise SystemExit(f"the video has no frame {index}")


if __name__ == "__main__":
    main()
