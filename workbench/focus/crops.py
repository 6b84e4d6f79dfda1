"""Which part of a frame each focus measure scores, and the note that says so.

A Haar level halves each side, so a measure of ``k`` levels scores the largest
top-left crop whose sides are multiples of ``2**k``; the DCT measures score whole
8 x 8 tiles (REFERENCE.md section 3: crop odd sizes and say so). Every other
measure scores the whole frame.
"""

from __future__ import annotations

from collections.abc import Mapping

from workbench.focus.dct import BLOCK_PX

__all__ = ["crop_block_px", "crop_notes"]

#: Decomposition levels of the measures that crop to them (E_THF1, M1, M2 and the Pertuz
#: level-1 operators: 1; E_PHF2 and M3: 2; M_w and WAVR: 3).
_LEVELS = {
    "e_thf1": 1,
    "thf1_energy": 1,
    "m1": 1,
    "m2": 1,
    "wavs": 1,
    "wavv": 1,
    "e_phf2": 2,
    "phf2_energy": 2,
    "m3": 2,
    "m_w": 3,
    "wavr": 3,
}


def crop_block_px(name: str, options: Mapping[str, object] | None = None) -> int:
    """Side (px) that measure ``name`` crops a frame's sides to multiples of (1: no crop).

    ``options`` are the measure's keyword options: ``levels`` of ``haar_entropy``,
    ``block_px`` of ``dcte`` and ``dctr``.
    """
    options = options or {}
    if name in _LEVELS:
        return 2 ** _LEVELS[name]
    if name == "haar_entropy":
        return 2 ** int(options.get("levels", 3))
    if name in ("dcte", "dctr"):
        return int(options.get("block_px", BLOCK_PX))
    return 1


def crop_notes(frame_shape: tuple[int, int], options: Mapping[str, Mapping[str, object]]) -> list[str]:
    """One note listing the measures of ``options`` that drop edge rows or columns, and what they score.

    ``options`` maps each scored measure to its keyword options. Measures with the
    same crop are named together, e.g. ``e_thf1, m1: top-left 240 x 322 px; e_phf2:
    240 x 320 px of the 241 x 323 frames``; no note when no measure crops.
    """
    rows, cols = frame_shape
    by_crop: dict[tuple[int, int], list[str]] = {}
    for name, opts in options.items():
        b = crop_block_px(name, opts)
        crop = ((rows // b) * b, (cols // b) * b)
        if crop != (rows, cols):
            by_crop.setdefault(crop, []).append(name)
    if not by_crop:
        return []
    parts = [f"{', '.join(names)}: {r} x {c} px" for (r, c), names in sorted(by_crop.items(), reverse=True)]
    return [f"cropped at the bottom/right, {'; '.join(parts)} of the {rows} x {cols} frames are scored"]
