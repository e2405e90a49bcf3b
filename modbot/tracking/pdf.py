"""A minimal PDF writer: pages of exact size with grayscale images placed at exact sizes,
lines and Helvetica text. Enough for a marker sheet, so that nothing heavier is needed
and the geometry is exactly what was asked for (1 pt = 1/72 inch, no rounding to pixels).
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np

#: Points per millimetre.
PT_PER_MM = 72.0 / 25.4


def _text_literal(text: str) -> bytes:
    raw = text.encode("latin-1", errors="replace")
    return b"(" + raw.replace(b"\\", b"\\\\").replace(b"(", b"\\(").replace(b")", b"\\)") + b")"


@dataclass
class Page:
    """One page: its size in mm and the drawing operations placed on it (in mm from the
    bottom-left corner, as PDF counts)."""

    width_mm: float
    height_mm: float
    _ops: list[bytes] = field(default_factory=list)
    images: list[np.ndarray] = field(default_factory=list)

    def image(self, pixels: np.ndarray, x_mm: float, y_mm: float, width_mm: float, height_mm: float) -> None:
        """Place a uint8 grayscale image with its bottom-left corner at (x, y), stretched to the size given."""
        name = f"/Im{len(self.images)}"
        self.images.append(pixels)
        k = PT_PER_MM
        self._ops.append(
            f"q {width_mm * k:.4f} 0 0 {height_mm * k:.4f} {x_mm * k:.4f} {y_mm * k:.4f} cm {name} Do Q".encode()
        )

    def text(self, x_mm: float, y_mm: float, text: str, size_pt: float = 10.0) -> None:
        """Helvetica text with its baseline starting at (x, y)."""
        k = PT_PER_MM
        self._ops.append(
            f"BT /F1 {size_pt:g} Tf {x_mm * k:.4f} {y_mm * k:.4f} Td ".encode() + _text_literal(text) + b" Tj ET"
        )

    def line(self, points_mm: list[tuple[float, float]], width_mm: float = 0.3, close: bool = False) -> None:
        """A polyline (filled when `close`: a small arrow head, a tick)."""
        k = PT_PER_MM
        path = " ".join(f"{x * k:.4f} {y * k:.4f} {'m' if i == 0 else 'l'}" for i, (x, y) in enumerate(points_mm))
        self._ops.append(f"q {width_mm * k:.4f} w {path} {'h f' if close else 'S'} Q".encode())

    def content(self) -> bytes:
        return b"\n".join(self._ops)


def render(pages: list[Page], title: str) -> bytes:
    """The PDF file of `pages`."""
    objects: list[bytes] = []

    def add(body: bytes) -> int:
        objects.append(body)
        return len(objects)

    catalog = add(b"")  # filled once the page tree's number is known
    tree = add(b"")
    font = add(b"<< /Type /Font /Subtype /Type1 /BaseFont /Helvetica /Encoding /WinAnsiEncoding >>")
    info = add(b"<< /Title " + _text_literal(title) + b" /Producer (modbot) >>")
    kids: list[int] = []
    for page in pages:
        xobjects = []
        for i, pixels in enumerate(page.images):
            data = zlib.compress(pixels.tobytes(), 9)
            head = (
                f"<< /Type /XObject /Subtype /Image /Width {pixels.shape[1]} /Height {pixels.shape[0]} "
                f"/ColorSpace /DeviceGray /BitsPerComponent 8 /Interpolate false /Filter /FlateDecode "
                f"/Length {len(data)} >>"
            ).encode()
            number = add(head + b"\nstream\n" + data + b"\nendstream")
            xobjects.append(f"/Im{i} {number} 0 R")
        content = page.content()
        stream = add(f"<< /Length {len(content)} >>".encode() + b"\nstream\n" + content + b"\nendstream")
        k = PT_PER_MM
        kids.append(
            add(
                (
                    f"<< /Type /Page /Parent {tree} 0 R /MediaBox [0 0 {page.width_mm * k:.4f} "
                    f"{page.height_mm * k:.4f}] /Resources << /Font << /F1 {font} 0 R >> "
                    f"/XObject << {' '.join(xobjects)} >> >> /Contents {stream} 0 R >>"
                ).encode()
            )
        )
    objects[catalog - 1] = f"<< /Type /Catalog /Pages {tree} 0 R >>".encode()
    objects[tree - 1] = f"<< /Type /Pages /Kids [{' '.join(f'{n} 0 R' for n in kids)}] /Count {len(kids)} >>".encode()
    out = bytearray(b"%PDF-1.4\n%\xe2\xe3\xcf\xd3\n")
    offsets = []
    for number, body in enumerate(objects, start=1):
        offsets.append(len(out))
        out += f"{number} 0 obj\n".encode() + body + b"\nendobj\n"
    xref = len(out)
    out += f"xref\n0 {len(objects) + 1}\n0000000000 65535 f \n".encode()
    out += b"".join(f"{offset:010d} 00000 n \n".encode() for offset in offsets)
    out += f"trailer\n<< /Size {len(objects) + 1} /Root {catalog} 0 R /Info {info} 0 R >>\n".encode()
    out += f"startxref\n{xref}\n%%EOF\n".encode()
    return bytes(out)
