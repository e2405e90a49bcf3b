"""The one definition of the fiducials: the robot's marker and the floor board.

Everything that prints, draws or detects a marker (``modbot markers``, the tracker, the
bench twin's camera) takes its dictionary, ids and sizes from here, so they cannot drift.

* The **robot marker** is ArUco id :data:`ROBOT_MARKER_ID` of :data:`DICTIONARY`, stuck on
  the root module's top face, its top edge towards the robot's front. Its size is the side
  of the black square (:data:`DEFAULT_MARKER_MM` unless given), the outer black border
  included, the white quiet zone around it not.
* The **floor board** is a ChArUco board (:data:`FLOOR_BOARD`): 7 × 5 squares of 35 mm with
  26 mm markers, 245 × 175 mm, which fits one A4 or US Letter page in landscape with
  at least 17 mm to spare on every side, so it prints at true scale on either without
  tiling. Its markers use ids from ``first_id`` up (1..17), never the robot's id 0.
  The floor frame is the board's as it lies printed side up: origin at the board's
  bottom-left corner (as the page is read), x along the long side, y towards the page's
  top, z up out of the floor; headings are counter-clockwise from +x.

Images are uint8 grayscale (0 black, 255 white). :func:`marker_image` has no quiet zone:
its whole side is the black square. :func:`sticker_image` adds the quiet zone of
:data:`QUIET_BITS` marker bits on each side (the marker is 6/8 of the sticker's side).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from modbot.errors import ModbotError

if TYPE_CHECKING:
    import numpy as np

#: The ArUco id of the marker on the robot's root module.
ROBOT_MARKER_ID: int = 0
#: The ArUco dictionary of the robot marker and the floor board (OpenCV's name).
DICTIONARY: str = "DICT_4X4_50"
#: Side of the robot marker's black square (mm) unless ``--marker-mm`` says otherwise.
DEFAULT_MARKER_MM: float = 60.0
#: Bits across a marker of :data:`DICTIONARY` including its black border of one bit.
MARKER_BITS: int = 6
#: White quiet zone around a printed marker, in marker bits per side.
QUIET_BITS: int = 1
#: Marker sizes modbot accepts (mm): a 4×4 marker smaller than 10 mm is a few pixels on a
#: bench camera; larger than 150 mm does not fit a page with its quiet zone.
MARKER_MM_RANGE: tuple[float, float] = (10.0, 150.0)

INSTALL_HINT = 'pip install "modbot[camera]" (or pip install -e ".[camera]" in a checkout)'


class TrackingError(ModbotError):
    """A marker, a board, a video source or a track is not what tracking needs."""


@dataclass(frozen=True)
class BoardSpec:
    """A ChArUco floor board: squares across (x) and down (y), their side and the markers'
    side in metres, the dictionary, and the id of its first marker."""

    squares_x: int
    squares_y: int
    square_m: float
    marker_m: float
    dictionary: str
    first_id: int

    @property
    def size_m(self) -> tuple[float, float]:
        """Width and height of the board (m)."""
        return self.squares_x * self.square_m, self.squares_y * self.square_m

    @property
    def marker_count(self) -> int:
        """How many markers the board carries (one on every other square)."""
        return (self.squares_x * self.squares_y) // 2

    @property
    def ids(self) -> list[int]:
        """The board's marker ids, in OpenCV's order."""
        return list(range(self.first_id, self.first_id + self.marker_count))


#: The floor board modbot prints, draws and detects (see the module's docstring).
FLOOR_BOARD: BoardSpec = BoardSpec(
    squares_x=7, squares_y=5, square_m=0.035, marker_m=0.026, dictionary=DICTIONARY, first_id=1
)


def require_cv2() -> Any:
    """The cv2 module with its aruco part, or a TrackingError saying how to install it."""
    try:
        import cv2
    except ImportError:
        raise TrackingError(f"camera tracking needs OpenCV: {INSTALL_HINT}") from None
    if not hasattr(cv2, "aruco"):
        raise TrackingError(f"this OpenCV has no aruco module: {INSTALL_HINT}")
    return cv2


def check_marker_mm(value: float) -> float:
    """`value` when it is a finite marker size inside :data:`MARKER_MM_RANGE`, else a TrackingError."""
    lo, hi = MARKER_MM_RANGE
    if not (value == value and lo <= value <= hi):  # NaN fails the first test
        raise TrackingError(f"the marker size must be between {lo:g} and {hi:g} mm, not {value!r}")
    return float(value)


def dictionary(name: str = DICTIONARY) -> Any:
    """OpenCV's predefined ArUco dictionary `name`."""
    cv2 = require_cv2()
    code = getattr(cv2.aruco, name, None)
    if not isinstance(code, int):
        raise TrackingError(f"unknown ArUco dictionary {name!r}")
    return cv2.aruco.getPredefinedDictionary(code)


def charuco_board(spec: BoardSpec = FLOOR_BOARD) -> Any:
    """OpenCV's CharucoBoard for `spec` (its ids from ``first_id`` up)."""
    cv2 = require_cv2()
    import numpy as np

    return cv2.aruco.CharucoBoard(
        (spec.squares_x, spec.squares_y),
        spec.square_m,
        spec.marker_m,
        dictionary(spec.dictionary),
        np.asarray(spec.ids, dtype=np.int32),
    )


def _check_pixels(pixels: int, least: int) -> None:
    if not isinstance(pixels, int) or isinstance(pixels, bool) or not least <= pixels <= 20000:
        raise TrackingError(f"a marker image needs {least}..20000 pixels per side, not {pixels!r}")


def marker_image(marker_id: int, pixels: int, border_bits: int = 1) -> np.ndarray:
    """Marker `marker_id` of :data:`DICTIONARY` as a `pixels` × `pixels` uint8 image, the
    black border of `border_bits` bits included and no quiet zone (the image is the black
    square; put white around it)."""
    cv2 = require_cv2()
    _check_pixels(pixels, 4 + 2 * border_bits)
    if not 0 <= marker_id < 50:
        raise TrackingError(f"{DICTIONARY} has ids 0..49, not {marker_id}")
    image: np.ndarray = cv2.aruco.generateImageMarker(dictionary(), marker_id, pixels, borderBits=border_bits)
    return image


def sticker_image(marker_id: int, pixels: int) -> np.ndarray:
    """Marker `marker_id` with its white quiet zone of :data:`QUIET_BITS` bits per side, as
    a `pixels` × `pixels` uint8 image (the black square is MARKER_BITS/(MARKER_BITS+2) of it)."""
    import numpy as np

    total = MARKER_BITS + 2 * QUIET_BITS
    _check_pixels(pixels, total)
    inner = round(pixels * MARKER_BITS / total)
    out = np.full((pixels, pixels), 255, dtype=np.uint8)
    start = (pixels - inner) // 2
    out[start : start + inner, start : start + inner] = marker_image(marker_id, inner)
    return out


def board_image(spec: BoardSpec, pixels_per_m: float) -> np.ndarray:
    """The board `spec` as a uint8 image of exactly its size at `pixels_per_m` (no margin);
    row 0 is the board's top edge (its +y side in the floor frame)."""
    if not (pixels_per_m == pixels_per_m and 100.0 <= pixels_per_m <= 100_000.0):
        raise TrackingError(f"a board image needs 100..100000 pixels per metre, not {pixels_per_m!r}")
    width_m, height_m = spec.size_m
    size = (round(width_m * pixels_per_m), round(height_m * pixels_per_m))
    image: np.ndarray = charuco_board(spec).generateImage(size, marginSize=0, borderBits=1)
    return image
