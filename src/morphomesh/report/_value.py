"""The fidelity report's value: its figures, its checks, and how it reads in a terminal."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field

import numpy as np

from .._mesh import area_bound
from ._quality import DEGENERATE_ANGLE, DEGENERATE_AREA

__all__ = ["FidelityReport"]


@dataclass
class FidelityReport:
    """Figures of merit of a mesh against its mask (see `fidelity_report`)."""

    shape: tuple
    n_points: int
    n_triangles: int
    triangles_per_pixel: float
    min_angle: dict
    radius_ratio: dict
    area: dict
    hausdorff_contour: float
    hausdorff_interpixel: float
    topology: dict
    conformity: dict
    pixel_disagreement: float
    sample_step: float
    checks: dict = field(default_factory=dict)
    interfaces: dict = field(default_factory=dict)
    adjacency: dict = field(default_factory=dict)
    junctions: dict = field(default_factory=dict)
    n_labels: int = 2
    pixels_in_other_label: int = 0
    periodic: dict | None = None

    @property
    def ok(self) -> bool:
        """All the checks pass (Hausdorff, topology, conformity, pixel agreement)."""
        return all(self.checks.values())

    @property
    def areas_off(self) -> list:
        """The labels whose mesh area differs from their pixel count n by more than
        0.001·n + 0.5 px² (what ``exact_areas`` keeps; `area` holds every label's figures)."""
        return [k for k, a in self.area.items() if abs(a["mesh"] - a["pixels"]) > _bound(a)]

    @property
    def worst_area_error(self) -> float:
        """The largest |mesh area − pixel count| over the labels, in px²."""
        return max((abs(a["mesh"] - a["pixels"]) for a in self.area.values()), default=0.0)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["ok"] = self.ok
        return _plain(d)

    def to_json(self, **kw) -> str:
        return json.dumps(self.to_dict(), **kw)

    def summary(self) -> str:
        """A few lines for a terminal or a widget: worst values and where they occur."""
        t = self.topology
        torus = t.get("on") == "torus"  # periodic: components and Euler characteristic
        second, word = ("euler", "Euler") if torus else ("holes", "holes")
        if self.n_labels <= 4:
            ph = ", ".join(
                f"label {p}: {t['image'][p]['components']} comp/{t['image'][p][second]} {word} "
                f"(mesh {t['mesh'][p]['components']}/{t['mesh'][p][second]})"
                for p in sorted(t["image"])
            )
        else:
            bad = t.get("labels_differing", [])
            ph = f"{self.n_labels} labels" + (
                f"; differing: {', '.join(map(str, bad[:5]))}" if bad else ", each as the image"
            )
        worst = ""
        if self.interfaces:
            k_i = max(self.interfaces, key=lambda k: self.interfaces[k]["hausdorff_interpixel"])
            k_c = max(self.interfaces, key=lambda k: self.interfaces[k]["hausdorff_contour"])
            if len(self.interfaces) > 1:
                worst = f" (worst at interfaces {k_c} and {k_i} of {len(self.interfaces)})"
        lines = [
            f"{self.n_triangles} triangles, {self.n_points} points "
            f"({self.triangles_per_pixel:.4f} per pixel of {self.shape[0]}x{self.shape[1]})",
            f"min angle: min {self.min_angle['min']:.1f}, p5 {self.min_angle['p5']:.1f}, "
            f"median {self.min_angle['median']:.1f} deg; under 20 deg: "
            f"{100 * self.min_angle['fraction_below_20']:.2f} %" + _below_bound(self.min_angle),
            f"Hausdorff: to contour pixel centres {self.hausdorff_contour:.3f} px, "
            f"to inter-pixel boundary {self.hausdorff_interpixel:.3f} px{worst}",
            f"topology{' on the torus' if torus else ''} "
            f"{'kept' if t['match'] else 'CHANGED'}: {ph}",
        ]
        if self.periodic is not None:
            s = self.periodic
            lines.append(
                f"periodic: sides {'match' if s['match'] else 'DO NOT MATCH'} "
                f"({s['pairs']} side vertex pairs"
                + (
                    f"; {s['unmatched_vertices']} vertices and {s['unmatched_side_edges']} "
                    "side edges without a partner"
                    if not s["match"]
                    else ""
                )
                + ")"
            )
        if self.adjacency and self.n_labels > 2:
            a, j = self.adjacency, self.junctions
            lines.append(
                f"adjacency {'kept' if a['match'] else 'CHANGED'} ({a['image_pairs']} pairs); "
                f"junctions {j['image']} (mesh {j['mesh']}, within {j['max_distance']:.2f} px)"
            )
        lines.append(self._area_line())
        lines += [
            f"conformity {'exact' if self.conformity['ok'] else 'BROKEN'}"
            + (
                f" ({self.conformity['degenerate_triangles']} degenerate triangles: smallest "
                f"angle under {DEGENERATE_ANGLE} deg or area under {DEGENERATE_AREA} px²)"
                if self.conformity.get("degenerate_triangles")
                else ""
            )
            + "; pixels in another "
            f"label: {self.pixels_in_other_label} ({100 * self.pixel_disagreement:.3f} %)",
            "checks: "
            + (
                "all pass"
                if self.ok
                else "FAILED " + ", ".join(k for k, v in self.checks.items() if not v)
            ),
        ]
        return "\n".join(lines)

    def _area_line(self) -> str:
        """The summary's line on the labels' areas against their pixel counts."""
        if not self.area:
            return "areas: no label"
        k = max(self.area, key=lambda k: abs(self.area[k]["mesh"] - self.area[k]["pixels"]))
        a = self.area[k]
        worst = (
            f"label {k}: {a['mesh']:.2f} against {a['pixels']} px², "
            f"{100 * a['relative_error']:+.3f} %"
        )
        off = self.areas_off
        if not off:
            return f"areas: every label within 0.001·n + 0.5 px² of its n pixels (worst {worst})"
        return (
            f"areas: {len(off)} labels off their pixel count by more than 0.001·n + 0.5 px² "
            f"(worst {worst})"
        )


def _bound(a: dict) -> float:
    """`area_bound` of one label's entry in `FidelityReport.area`."""
    return float(area_bound(a["pixels"]))


def _below_bound(m: dict) -> str:
    """The summary's words on triangles under the requested bound, and why."""
    n = m.get("below_bound")
    if not n:
        return ""
    parts = [
        (m.get("below_bound_at_input_angles", 0), "at angles of the input between two boundary "
         "segments (junctions, sharp corners)"),
        (m.get("below_bound_seditious", 0), "with a seditious shortest edge (two segments split "
         "at one distance from the small angle they make: Triangle leaves these to end)"),
        (m.get("below_bound_unsplit_segments", 0), "in a mesh whose segments Triangle could not "
         "split (Y: the periodic fallback)"),
        (m.get("below_bound_unexplained", 0), "UNEXPLAINED"),
    ]  # fmt: skip
    if "below_bound_unexplained" not in m:  # a report from before the rule: the two counts
        at = m.get("below_bound_at_input_angles", 0)
        parts = [(at, parts[0][1]), (n - at, "elsewhere (the quality bound is not guaranteed "
                 "next to small input angles)")]  # fmt: skip
    said = [f"{k} {why}" for k, why in parts if k]
    return f"; {n} under the requested {m['bound']:g} deg: " + ", ".join(said)


def _plain(x):
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, float) and not np.isfinite(x):
        return None if np.isnan(x) else ("inf" if x > 0 else "-inf")
    return x
