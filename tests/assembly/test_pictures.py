"""Pictures a builder can follow, checked from the renderer's own list of what it drew:
labels (servo IDs, module numbers) at module centres, the highlight, the parent face, the
axes and front arrow, the legend and the horn marks."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from modbot.assembly.instructions import assembly_guide, overview_title, step_title
from modbot.assembly.render import Picture, render_pictures
from modbot.assembly.robot_file import RobotFile, robot_from_genome
from modbot.genome.tree import Genome, rect, servo

W, H = 800, 600


def robot() -> RobotFile:
    """Root; servo on +x (turned) with a Rect on its far end; servo on +z; Rect on -y."""
    g = Genome(
        rect(
            0,
            **{
                "+x": servo((0.5, 1.0, 0.0, 0.1), 1, **{"+x": rect()}),
                "+z": servo((-0.3, 1.5, 0.2, 0.0), 0),
                "-y": rect(1),
            },
        )
    )
    return robot_from_genome(g, first_id=5)  # IDs 5, 6: labels must be IDs, not module numbers


@pytest.fixture(scope="module")
def rendered(tmp_path_factory: pytest.TempPathFactory) -> tuple[RobotFile, list[dict[str, Any]], Path]:
    r = robot()
    guide = assembly_guide(r)
    out = tmp_path_factory.mktemp("pictures")
    n = len(guide.steps)
    pictures = [Picture(out / "robot.png", n, None, overview_title(guide))]
    pictures += [
        Picture(out / f"step-{s.number:02d}.png", s.number, s.number - 1, step_title(s, n)) for s in guide.steps
    ]
    outcome = render_pictures(r.genome, pictures, servo_ids={j.path: j.servo_id for j in r.joints})
    if not outcome.ok:
        pytest.skip(f"no off-screen OpenGL here: {outcome.reason}")
    assert len(outcome.manifests) == len(pictures)
    return r, list(outcome.manifests), out


def test_every_module_is_labelled_with_its_servo_id_or_its_number(rendered: Any) -> None:
    r, manifests, _ = rendered
    overview = manifests[0]
    modules = r.phenotype().modules
    ids = {j.path: j.servo_id for j in r.joints}
    assert [lab["module"] for lab in overview["labels"]] == [pm.index + 1 for pm in modules]
    for lab, pm in zip(overview["labels"], modules):
        if pm.movable:
            assert lab["kind"] == "servo" and lab["text"] == f"ID {ids[pm.path]}" and lab["servo_id"] == ids[pm.path]
        else:
            assert lab["kind"] == "rect" and lab["text"] == str(pm.index + 1)
    assert {lab["text"] for lab in overview["labels"]} == {"1", "ID 5", "3", "ID 6", "5"}
    xy = np.array([lab["xy"] for lab in overview["labels"]])
    assert ((xy >= 0) & (xy < [W, H])).all()  # inside the picture
    assert len(np.unique(xy.round(), axis=0)) == len(modules)  # one place per module
    assert overview["highlight"] is None and overview["faces"] == []
    assert overview["title"] == "The whole robot: 5 modules (3 Rect, 2 servo)"


def test_labels_sit_at_the_projected_module_centres(rendered: Any) -> None:
    # the servo module of step 2 lies between the root (module 1) and its far-end Rect (5):
    # its centre, and so its label, lies between theirs on the picture as in the world
    _, manifests, _ = rendered
    by_module = {lab["module"]: np.array(lab["xy"]) for lab in manifests[0]["labels"]}
    a, mid, b = by_module[1], by_module[2], by_module[5]
    t = np.dot(mid - a, b - a) / np.dot(b - a, b - a)
    assert 0.2 < t < 0.6 and np.linalg.norm(a + t * (b - a) - mid) < 12


def test_each_step_highlights_the_new_module_and_names_its_parent_face(rendered: Any) -> None:
    r, manifests, _ = rendered
    steps = assembly_guide(r).steps
    for step, m in zip(steps, manifests[1:]):
        assert m["modules"] == step.number and len(m["labels"]) == step.number
        assert m["highlight"]["module"] == step.number
        names = m["highlight"]["geoms"]
        assert names == (
            [f"m{step.number - 1}"]
            if step.type == "rect"
            else [f"m{step.number - 1}_fixed", f"m{step.number - 1}_moving"]
        )
        assert m["title"].startswith(f"Step {step.number} of {len(steps)}: ")
        if step.parent is None:
            assert m["faces"] == []
            continue
        (face,) = m["faces"]
        assert face["module"] == step.parent and face["face"] == str(step.socket).upper()
        assert face["for_module"] == step.number and face["text"] == f"{face['face']} of {step.parent}"
        assert f"on the {face['face']} face of module {step.parent}" in m["title"]
        legend = [e["text"] for e in m["legend"]]
        assert "the module added in this step" in legend


def test_axes_front_arrow_legend_and_horn_marks(rendered: Any) -> None:
    r, manifests, _ = rendered
    servo_numbers = [pm.index + 1 for pm in r.phenotype().modules if pm.movable]
    for m in manifests:
        assert [a["axis"] for a in m["axes"]] == ["X", "Y", "Z"]
        assert m["front"]["direction"] == pytest.approx([1.0, 0.0, 0.0])  # the root's +X, orientation 0
        assert m["horn_marks"] == [n for n in servo_numbers if n <= m["modules"]]
        legend = " / ".join(e["text"] for e in m["legend"])
        has_servo = bool(m["horn_marks"])
        assert ("fixed half" in legend and "moving half" in legend and "horn side" in legend) == has_servo
        assert "world axes" in legend and "front" in legend
    overview = manifests[0]
    assert "the module added in this step" not in [e["text"] for e in overview["legend"]]
    fixed, moving = (e["rgba"] for e in overview["legend"] if e["text"].startswith("servo:"))
    assert fixed != moving  # the two halves in two colours


def test_the_pictures_are_written(rendered: Any) -> None:
    _, manifests, out = rendered
    for m in manifests:
        image = Image.open(m["file"])
        assert image.size == (W, H)
    assert sorted(p.name for p in out.glob("*.png")) == ["robot.png"] + [f"step-{k:02d}.png" for k in range(1, 6)]
