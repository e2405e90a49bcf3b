"""The marker definitions: the images are what they say (detected as the right ids, sized exactly)."""

from __future__ import annotations

import numpy as np
import pytest

from modbot.tracking import markers

cv2 = pytest.importorskip("cv2")


def test_the_robot_marker_image_is_detected_as_the_robot_id() -> None:
    sticker = markers.sticker_image(markers.ROBOT_MARKER_ID, 240)
    page = np.full((400, 400), 255, np.uint8)
    page[80:320, 80:320] = sticker
    detector = cv2.aruco.ArucoDetector(markers.dictionary())
    corners, ids, _ = detector.detectMarkers(page)
    assert ids is not None and ids.ravel().tolist() == [markers.ROBOT_MARKER_ID]
    quad = np.asarray(corners[0]).reshape(4, 2)
    side = np.linalg.norm(quad[1] - quad[0])
    assert side == pytest.approx(240 * 6 / 8, abs=1.5)  # the black square is 6/8 of the sticker


def test_marker_image_is_the_black_square_alone() -> None:
    image = markers.marker_image(3, 60)
    assert image.shape == (60, 60) and image.dtype == np.uint8
    assert image[0, :].max() == 0 and image[:, -1].max() == 0  # the border bit reaches the edge


def test_the_board_image_has_the_boards_size_and_is_found() -> None:
    spec = markers.FLOOR_BOARD
    image = markers.board_image(spec, 2000.0)
    assert image.shape == (round(spec.size_m[1] * 2000), round(spec.size_m[0] * 2000))
    padded = cv2.copyMakeBorder(image, 40, 40, 40, 40, cv2.BORDER_CONSTANT, value=255)
    _, ids, _, _ = cv2.aruco.CharucoDetector(markers.charuco_board(spec)).detectBoard(padded)
    assert ids is not None and len(ids) == (spec.squares_x - 1) * (spec.squares_y - 1)
    assert markers.ROBOT_MARKER_ID not in spec.ids


def test_the_board_fits_a4_and_letter_in_landscape() -> None:
    width, height = markers.FLOOR_BOARD.size_m
    for page_w, page_h in ((0.297, 0.210), (0.2794, 0.2159)):
        assert width <= page_w - 0.03 and height <= page_h - 0.03


def test_bad_marker_sizes_are_refused() -> None:
    for bad in (float("nan"), 5.0, 500.0):
        with pytest.raises(markers.TrackingError):
            markers.check_marker_mm(bad)
