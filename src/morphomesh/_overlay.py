"""The command line's overlay figure: the mesh drawn over the image, as PNG or SVG.

Drawn with numpy and Pillow alone (no matplotlib: importing it would cost more than the whole
figure): the image as read, in grey, scaled by nearest neighbour; every triangle filled with
its phase's colour, half transparent (the triangles are scan-converted at the figure's
resolution, so the colours are the mesh's, not the image's); the triangle edges; the
interfaces in yellow; every pixel whose centre lies in a triangle of another phase in red; a
legend band below. The SVG is vector (one path per phase, one for the edges) over the image
embedded as PNG, for zooming.
"""

from __future__ import annotations

import base64
import io
import math
from pathlib import Path

import numpy as np

from ._geometry import triangle_pixels
from ._mesh import INTERFACE, Mesh

__all__ = ["SUFFIXES", "overlay_scale", "write_overlay"]

SUFFIXES = (".png", ".svg")
_BINARY = {0: (92, 140, 217), 1: (250, 140, 51)}
_TAB20 = [
    (31, 119, 180), (174, 199, 232), (255, 127, 14), (255, 187, 120), (44, 160, 44),
    (152, 223, 138), (214, 39, 40), (255, 152, 150), (148, 103, 189), (197, 176, 213),
    (140, 86, 75), (196, 156, 148), (227, 119, 194), (247, 182, 210), (127, 127, 127),
    (199, 199, 199), (188, 189, 34), (219, 219, 141), (23, 190, 207), (158, 218, 229),
]  # fmt: skip
_EDGE = (20, 20, 20)
_IFACE = (255, 242, 26)
_WRONG = (230, 0, 0)
_FACE_ALPHA = 0.35
_EDGE_ALPHA = 0.6


def overlay_scale(shape, scale: float | None = None) -> float:
    """Figure pixels per image pixel: `scale`, or by default a whole number that makes the
    longer side at least 1200 px (at most 16 px per image pixel; 1 from 1200 px on, and less
    than 1 above 4096 px so the figure stays under 4096 px)."""
    if scale is not None:
        return float(scale)
    n = max(shape)
    if n > 4096:
        return 4096 / n
    return float(min(16, max(1, math.ceil(1200 / n))))


def _colours(phases: np.ndarray) -> np.ndarray:
    """(P, 3) uint8 colour of each phase (sorted values)."""
    if set(phases.tolist()) <= {0, 1}:
        return np.array([_BINARY[int(p)] for p in phases], np.uint8)
    return np.array([_TAB20[k % 20] for k in range(len(phases))], np.uint8)


def _grey8(grey) -> np.ndarray:
    g = np.asarray(grey, dtype=np.float64)
    lo, hi = float(g.min()), float(g.max())
    return np.round((g - lo) * (255.0 / (hi - lo if hi > lo else 1.0))).astype(np.uint8)


def _triangle_raster(P: np.ndarray, Ho: int, Wo: int, chunk: int = 4_000_000) -> np.ndarray:
    """Index of the triangle covering each figure pixel centre (-1 for none).

    `P` is (T, 3, 2), vertices in figure pixels (row, col), pixel centres at whole numbers.
    Triangles are scan-converted row by row between their edge crossings.
    """
    out = np.full((Ho, Wo), -1, np.int64)
    for rows, cols, tri in triangle_pixels(P, Ho, Wo, chunk):
        out[rows, cols] = tri
    return out


def _segment_pixels(A: np.ndarray, B: np.ndarray, Ho: int, Wo: int):
    """(rows, cols) of the figure pixels along the segments A -> B (figure pixel coords)."""
    n = np.ceil(np.hypot(*(B - A).T) * 1.5).astype(np.int64) + 1
    k = np.repeat(np.arange(len(A)), n)
    t = (np.arange(len(k)) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(np.maximum(n - 1, 1), n)
    q = A[k] + t[:, None] * (B[k] - A[k])
    rr = np.clip(np.rint(q[:, 0]).astype(np.int64), 0, Ho - 1)
    cc = np.clip(np.rint(q[:, 1]).astype(np.int64), 0, Wo - 1)
    return rr, cc


def _unique_edges(triangles: np.ndarray) -> np.ndarray:
    e = np.sort(np.r_[triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]], axis=1)
    n = int(triangles.max()) + 1 if len(triangles) else 1
    key = np.unique(e[:, 0] * n + e[:, 1])
    return np.c_[key // n, key % n]


def _legend(phases, names: dict, n_wrong) -> list[tuple[tuple, str]]:
    binary = set(phases.tolist()) <= {0, 1}
    default = {0: "complement", 1: "object"} if binary else {}
    colours = _colours(phases)
    shown = min(len(phases), 12)
    items = [
        (
            tuple(int(v) for v in colours[k]),
            str(names.get(int(p), default.get(int(p), f"label {p}"))),
        )
        for k, p in enumerate(phases[:shown])
    ]
    if len(phases) > shown:
        items.append((None, f"... {len(phases)} labels in all"))
    items.append((_IFACE, "interface"))
    items.append((_WRONG, f"pixel in the wrong phase: {n_wrong}"))
    return items


def _png(grey8, mesh: Mesh, s: float, wrong, items, path: Path) -> None:
    from PIL import Image, ImageDraw, ImageFont

    from .io import atomic_output

    H, W = mesh.shape
    Ho, Wo = max(1, round(H * s)), max(1, round(W * s))
    ri = np.minimum(((np.arange(Ho) + 0.5) / s).astype(np.int64), H - 1)
    ci = np.minimum(((np.arange(Wo) + 0.5) / s).astype(np.int64), W - 1)
    g = grey8[ri][:, ci].astype(np.uint16)[:, :, None]
    P = (mesh.points + 0.5) * s - 0.5  # figure pixel coordinates (row, col)
    tri = _triangle_raster(P[mesh.triangles], Ho, Wo)
    phases, rank = np.unique(mesh.phase, return_inverse=True)
    # blend in 8-bit fixed point: out = (g (256 - a) + colour a) / 256, a = 0 off the mesh
    colour = np.vstack([_colours(phases), np.zeros((1, 3), np.uint8)]).astype(np.uint16)
    alpha = np.r_[np.full(len(phases), round(256 * _FACE_ALPHA)), 0].astype(np.uint16)
    pr = np.append(rank.ravel(), len(phases))[tri]  # tri = -1 picks the last entry
    a = alpha[pr][:, :, None]
    img = ((g * (256 - a) + colour[pr] * a) >> 8).astype(np.uint8)
    e = _unique_edges(mesh.triangles)
    rr, cc = _segment_pixels(P[e[:, 0]], P[e[:, 1]], Ho, Wo)
    ea = round(256 * _EDGE_ALPHA)
    edge = np.array(_EDGE, np.uint16) * ea
    img[rr, cc] = ((img[rr, cc].astype(np.uint16) * (256 - ea) + edge) >> 8).astype(np.uint8)
    f = mesh.edges[mesh.edge_kind == INTERFACE]
    rr, cc = _segment_pixels(P[f[:, 0]], P[f[:, 1]], Ho, Wo)
    thick = max(1, round(s / 4))
    for dr in range(thick):
        for dc in range(thick):
            img[np.minimum(rr + dr, Ho - 1), np.minimum(cc + dc, Wo - 1)] = _IFACE
    if wrong is not None and wrong.any():
        img[wrong[ri][:, ci]] = _WRONG
    # the legend band
    size = int(np.clip(Wo / 70, 10, 18))
    try:
        font = ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        font = ImageFont.load_default()
    pad, box = size // 2, size
    widths = [box + pad * 2 // 3 + int(font.getlength(t)) + 2 * pad for _, t in items]
    lines, cur, used = [], [], 0
    for it, w in zip(items, widths, strict=True):
        if cur and used + w > Wo:
            lines.append(cur)
            cur, used = [], 0
        cur.append((it, w))
        used += w
    lines.append(cur)
    line_h = int(size * 1.6)
    band = len(lines) * line_h + pad
    Wf = max(Wo, max(widths))
    canvas = Image.new("RGB", (Wf, Ho + band), "white")
    canvas.paste(Image.fromarray(img), (0, 0))
    draw = ImageDraw.Draw(canvas)
    for k, line in enumerate(lines):
        x = max(0, (Wf - sum(w for _, w in line)) // 2) + pad
        y = Ho + pad // 2 + k * line_h + (line_h - box) // 2
        for (colour, text), w in line:
            if colour is not None:
                draw.rectangle((x, y, x + box, y + box), fill=colour, outline=(0, 0, 0))
            draw.text(
                (x + box + pad * 2 // 3, y + box / 2), text, fill=(0, 0, 0), font=font, anchor="lm"
            )
            x += w
    with atomic_output(path) as tmp:
        canvas.save(tmp, format="PNG", compress_level=1)


def _hex(c) -> str:
    r, g, b = (int(v) for v in c)
    return f"#{r:02x}{g:02x}{b:02x}"


def _path(polys: np.ndarray, close: bool) -> str:
    """SVG path data of polylines (K, n, 2) in (x, y), coordinates to 1/1000 px."""
    if len(polys) == 0:
        return ""
    q = np.round(polys * 1000).astype(np.int64)
    n = polys.shape[1]
    parts = []
    for k in range(n):
        parts.append(np.char.add("M " if k == 0 else " L ", q[:, k, 0].astype(str)))
        parts[-1] = np.char.add(parts[-1], np.char.add(" ", q[:, k, 1].astype(str)))
    s = parts[0]
    for p in parts[1:]:
        s = np.char.add(s, p)
    if close:
        s = np.char.add(s, " Z")
    return " ".join(s.tolist())


def _png_data(arr: np.ndarray) -> str:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(arr).save(buf, format="PNG")
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _svg(grey8, mesh: Mesh, s: float, wrong, items, path: Path) -> None:
    from .io import atomic_write_text

    H, W = mesh.shape
    k = 1000.0  # path coordinates are in 1/1000 image pixel, scaled back by a transform
    xy = np.c_[mesh.points[:, 1], mesh.points[:, 0]] + 0.5  # image corner at (0, 0)
    phases, rank = np.unique(mesh.phase, return_inverse=True)
    colours = _colours(phases)
    size = float(np.clip(W * s / 70, 10, 18)) / s  # in image pixels
    line_h = 1.6 * size
    per_line = max(1, int(W / (size * 14)))
    n_lines = math.ceil(len(items) / per_line)
    band = n_lines * line_h + size
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{W * s:.0f}" '
        f'height="{(H + band) * s:.0f}" viewBox="0 0 {W} {H + band:.3f}">',
        f'<rect x="0" y="0" width="{W}" height="{H + band:.3f}" fill="white"/>',
        f'<image x="0" y="0" width="{W}" height="{H}" preserveAspectRatio="none" '
        f'style="image-rendering:pixelated" href="{_png_data(grey8)}"/>',
        f'<g transform="scale({1 / k})">',
    ]
    rank = rank.ravel()
    for j in range(len(phases)):
        tri = mesh.triangles[rank == j]
        out.append(
            f'<path fill="{_hex(colours[j])}" fill-opacity="{_FACE_ALPHA}" stroke="none" '
            f'd="{_path(xy[tri], True)}"/>'
        )
    e = _unique_edges(mesh.triangles)
    sw = 0.5 / s * k
    out.append(
        f'<path fill="none" stroke="{_hex(_EDGE)}" stroke-opacity="{_EDGE_ALPHA}" '
        f'stroke-width="{sw:.1f}" d="{_path(xy[e], False)}"/>'
    )
    f = mesh.edges[mesh.edge_kind == INTERFACE]
    out.append(
        f'<path fill="none" stroke="{_hex(_IFACE)}" stroke-width="{3 * sw:.1f}" '
        f'stroke-linecap="round" d="{_path(xy[f], False)}"/>'
    )
    out.append("</g>")
    if wrong is not None and wrong.any():
        rgba = np.zeros((H, W, 4), np.uint8)
        rgba[wrong] = (*_WRONG, 255)
        out.append(
            f'<image x="0" y="0" width="{W}" height="{H}" preserveAspectRatio="none" '
            f'style="image-rendering:pixelated" href="{_png_data(rgba)}"/>'
        )
    out.append(f'<g font-family="sans-serif" font-size="{size:.3f}">')
    for n, (colour, text) in enumerate(items):
        row, col = divmod(n, per_line)
        x = col * W / per_line + size / 2
        y = H + size / 2 + row * line_h
        if colour is not None:
            out.append(
                f'<rect x="{x:.3f}" y="{y:.3f}" width="{size:.3f}" height="{size:.3f}" '
                f'fill="{_hex(colour)}" stroke="black" stroke-width="{size / 15:.3f}"/>'
            )
        esc = text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
        out.append(f'<text x="{x + 1.5 * size:.3f}" y="{y + 0.85 * size:.3f}">{esc}</text>')
    out += ["</g>", "</svg>", ""]
    atomic_write_text(path, "\n".join(out))


def write_overlay(path, grey, mesh: Mesh, *, labels=None, names=None, scale=None, wrong=None):
    """Draw the mesh over the image as read; PNG or SVG after the suffix of `path`.

    Parameters
    ----------
    path : str or Path
        Ends in ``.png`` or ``.svg``.
    grey : (M, N) array
        The image drawn under the mesh, in grey (the micrograph, not the mask meshed).
    mesh : Mesh
    labels : (M, N) array of int, optional
        The labels (or 0/1 mask) meshed, to find the pixels in the wrong phase.
    names : dict, optional
        Name of each phase in the legend (default complement/object, or ``label <value>``).
    scale : float, optional
        Figure pixels per image pixel (see `overlay_scale`).
    wrong : int, optional
        The number of pixels in the wrong phase if known (the report's): 0 skips finding them.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise ValueError(f"overlay {path}: the name must end in {' or '.join(SUFFIXES)}")
    H, W = mesh.shape
    s = overlay_scale((H, W), scale)
    g8 = _grey8(grey)
    wrong_mask = None
    n_wrong = 0
    if wrong is None or wrong > 0:
        from .report import pixel_phase

        wrong_mask = ~pixel_phase(mesh, labels)[0]
        n_wrong = int(np.count_nonzero(wrong_mask))
    phases = np.unique(mesh.phase)
    items = _legend(phases, dict(names or {}), n_wrong)
    (_svg if suffix == ".svg" else _png)(g8, mesh, s, wrong_mask, items, path)
