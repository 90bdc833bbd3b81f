"""Figures of the stereo benchmark (matplotlib, Agg)."""
from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np


def figures(result: dict[str, Any], examples: list[dict[str, Any]], out: Path) -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    recs = result["records"]
    # 1. error CDF per set and method
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, s in zip(axes, ("nominal", "hard")):
        for m in ("census", "ncc", "mi"):
            err = np.sort([r["methods"][m]["error_m"] for r in recs if r["set"] == s and m in r["methods"]])
            if err.size:
                ax.plot(np.clip(err, 1e-3, None), np.arange(1, err.size + 1) / err.size, label=m)
        ax.set_xscale("log")
        ax.axvline(1.0, color="k", lw=0.5, ls="--")
        ax.set_title(f"{s} set: position error (full stereo pipeline)")
        ax.set_xlabel("error [m]")
        ax.legend()
    axes[0].set_ylabel("fraction of panoramas")
    paths.append(_save(fig, out / "error_cdf.png"))
    # 2. coverage and height error by range band
    bands = [b for b in result["bands"]["nominal"] if b != "1.5-20"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    x = np.arange(len(bands))
    for k, s in enumerate(("nominal", "hard")):
        b = result["bands"][s]
        a1.bar(x + 0.4 * k, [b[i]["coverage_mean"] for i in bands], 0.4, label=s)
        a2.bar(x + 0.4 * k, [b[i]["height_median_abs_m"] or 0 for i in bands], 0.4, label=f"{s} median |dz|")
        a2.plot(x + 0.4 * k, [b[i]["height_p90_abs_m_median"] or 0 for i in bands], "k.", ms=8)
    for a, t in ((a1, "orthomosaic coverage (0.25 m cells)"), (a2, "DEM height error (1 m cells; dots: p90)")):
        a.set_xticks(x + 0.2, [f"{i} m" for i in bands])
        a.set_title(t)
        a.legend()
    paths.append(_save(fig, out / "coverage_height_by_band.png"))
    # 3. stage times
    st = {k[:-9]: v for k, v in result["stages"].items() if k.endswith("_median_s")}
    fig, ax = plt.subplots(figsize=(7, 3.5))
    ax.barh(list(st), list(st.values()))
    ax.set_xlabel("median seconds per panorama")
    ax.set_title("stage times")
    paths.append(_save(fig, out / "stage_times.png"))
    # 4. an example orthomosaic beside the orbital map at the found position
    if examples:
        ex = examples[0]
        fig, axes = plt.subplots(1, 3, figsize=(13, 4.5))
        for ax, key, title in zip(axes, ("ortho", "map", "dem"),
                                  ("rover orthomosaic (stereo)", "orbital map at the found position",
                                   "rover DEM (1 m)")):
            a = np.array(ex[key], dtype=float)
            ax.imshow(np.ma.masked_invalid(a), cmap="gray" if key != "dem" else "terrain")
            ax.set_title(title)
            ax.set_xticks([])
            ax.set_yticks([])
        paths.append(_save(fig, out / "example_orthomosaic.png"))
    return paths


def _save(fig, path: Path) -> Path:
    import matplotlib.pyplot as plt
    fig.tight_layout()
    tmp = path.with_name(f".{path.stem}.tmp.png")
    fig.savefig(tmp, dpi=110)
    plt.close(fig)
    tmp.replace(path)
    return path
