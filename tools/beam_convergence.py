"""The notched beam's crack initiation against resolution (issue 24, item 3), written to
docs/verification/beam_convergence.md (with .json and .png beside it).

    python tools/beam_convergence.py --run out/beam_convergence     # run the sweep, then report
    python tools/beam_convergence.py --report out/beam_convergence  # report an existing folder
    python tools/beam_convergence.py --run DIR --only beam_A --out DIR/bc.md  # smoke test (dx = 2 mm)

The runs are those of ``scenes/sweeps/beam_convergence.yaml``: the paper's beams A, B, C (Sec. 5.1,
Table 2) at fixed m = 3, dx = 2, 1, 0.5 mm, each also with the notch moved right by dx/4
(``_q``). Each run's ``summary.json`` gives the crack start ``t_crack_init`` [s] (the crack
tracker's first growth from the notch tip), the maximum crack speed ``crack_speed_max`` [m/s]
over the summary's ``speed_window`` and its ratio to ``c_R``, the crack's tip at the end (1 ms)
[m] and the energy balance error.

What the study claims is judged from the table: the crack start of the two finest beams within
5 % of each other, and moving the notch by dx/4 changes it by at most 2 %. The paper's 340 us
for beam B is of its Eq. 41 critical energy (this code gives 429 us with it), not of the
corrected one the runs use: it is shown, not judged.
"""

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from glass_convergence import _f, claim_rows, run_sweep  # noqa: E402  (the same sweep runner and formats)

ROOT = Path(__file__).resolve().parent.parent
SWEEP = ROOT / "scenes" / "sweeps" / "beam_convergence.yaml"
OUT_MD = ROOT / "docs" / "verification" / "beam_convergence.md"
TOL_FINEST = 0.05  # relative, the crack start between the two finest beams
TOL_SHIFT = 0.02  # relative, the crack start under a dx/4 move of the notch
PAPER_B = 340.0e-6  # [s] the paper's beam B (Case I), with its Eq. 41 critical energy


def row(label: str, summary: dict, note: str = "") -> dict:
    """The study's figures of one run (the module docstring), from its summary.json."""
    tips = [c["tip"] for c in summary.get("cracks") or [] if c.get("tip") is not None and not c.get("nucleated")]
    c_r, v = summary.get("c_R"), summary.get("crack_speed_max")
    return {
        "label": label,
        "note": note,
        "n_particles": summary.get("n_particles"),
        "dx": summary.get("dx"),
        "m": summary.get("m"),
        "t_crack_init": summary.get("t_crack_init"),
        "crack_speed_max": v,
        "speed_over_c_R": (v / c_r) if v is not None and c_r else None,
        "tip_y": max((t[1] for t in tips), default=None),
        "crack_length_final": summary.get("crack_length_final"),
        "energy_balance_error": summary.get("energy_balance_error"),
        "wall_time_s": summary.get("wall_time_s"),
        "status": summary.get("status"),
    }


def _load(file: Path):
    sys.path.insert(0, str(ROOT))
    from cbpd_taichi import sweep

    return sweep.load_sweep(file)


def rows_of(folder: Path, file: Path = SWEEP, labels=None) -> list:
    """The rows of the runs of the sweep ``file`` found in ``folder`` (sweep-file order)."""
    import yaml

    sys.path.insert(0, str(ROOT))
    from cbpd_taichi import sweep

    out = []
    for r in sweep.load_sweep(file).runs:
        if labels and r.label not in labels:
            continue
        p = Path(folder) / r.label / "summary.json"
        if not p.is_file():
            continue
        s = json.loads(p.read_text())
        scene = yaml.safe_load((Path(folder) / r.label / "config.yaml").read_text())
        s.setdefault("dx", scene["lattice"]["dx"])
        s.setdefault("m", scene["horizon"].get("m") or scene["horizon"]["delta"] / s["dx"])
        out.append(row(r.label, s, r.note))
    return out


def pairs(rows: list) -> list:
    """[(run, its _q run or None)], coarsest first."""
    by = {r["label"]: r for r in rows}
    out = [(r, by.get(r["label"] + "_q")) for r in rows if not r["label"].endswith("_q")]
    return sorted(out, key=lambda p: -p[0]["dx"])


def judge(rows: list) -> list:
    """(claim, met, figure) of the study's claims on these rows."""
    out = []
    ps = [p for p in pairs(rows) if p[0]["t_crack_init"] is not None]
    if len(ps) >= 2:
        a, b = ps[-2][0], ps[-1][0]
        d = abs(b["t_crack_init"] - a["t_crack_init"]) / a["t_crack_init"]
        out.append(
            (
                f"the crack start of the two finest beams (dx = {a['dx'] * 1e3:g} and {b['dx'] * 1e3:g} mm) "
                f"within {TOL_FINEST:.0%} of each other",
                d <= TOL_FINEST,
                f"{a['t_crack_init'] * 1e6:.0f} and {b['t_crack_init'] * 1e6:.0f} us: {d:.1%} apart",
            )
        )
    shifts = [
        (a["label"], (q["t_crack_init"] - a["t_crack_init"]) / a["t_crack_init"])
        for a, q in pairs(rows)
        if q is not None and None not in (a["t_crack_init"], q["t_crack_init"])
    ]
    if shifts:
        worst = max(shifts, key=lambda p: abs(p[1]))
        out.append(
            (
                f"moving the notch by dx/4 changes the crack start by at most {TOL_SHIFT:.0%}",
                abs(worst[1]) <= TOL_SHIFT,
                f"largest change {worst[1]:+.1%} ({worst[0]})",
            )
        )
    return out


def figure(rows: list, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for ax, key, scale, lab in (
        (ax1, "t_crack_init", 1e6, "crack start [us]"),
        (ax2, "crack_speed_max", 1.0, "maximum crack speed [m/s]"),
    ):
        pts = [(a["dx"] * 1e3, a[key] * scale) for a, _ in pairs(rows) if a[key] is not None]
        if pts:
            ax.plot(*zip(*pts, strict=True), "o-", color="C0", label="notch as given")
        q = [(b["dx"] * 1e3, b[key] * scale) for _, b in pairs(rows) if b is not None and b[key] is not None]
        if q:
            ax.plot(*zip(*q, strict=True), "s:", color="C0", mfc="none", label="notch moved dx/4")
        ax.set_xlabel("dx [mm] (m = 3)")
        ax.set_ylabel(lab)
        ax.invert_xaxis()
    ax1.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write(rows: list, md: Path, *, wall: float | None = None) -> Path:
    md = Path(md)
    md.parent.mkdir(parents=True, exist_ok=True)
    data = {"rows": rows, "judged": [list(j) for j in judge(rows)], "wall_s": wall}
    md.with_suffix(".json").write_text(json.dumps(data, indent=1) + "\n")
    figure(rows, md.with_suffix(".png"))
    head = (
        "| run | dx [mm] | m | particles | crack start [us] | max speed [m/s] | over c_R | tip height at 1 ms [mm] "
        "| crack length [mm] | balance error | wall [s] |\n" + "|---" + "|---:" * 10 + "|\n"
    )
    body = "".join(
        f"| {r['label']} | {r['dx'] * 1e3:g} | {r['m']:.3g} | {r['n_particles']:,} "
        f"| {_f(r['t_crack_init'], '{:.0f}', 1e6)} | {_f(r['crack_speed_max'], '{:.0f}')} "
        f"| {_f(r['speed_over_c_R'], '{:.2f}')} | {_f(r['tip_y'], '{:.1f}', 1e3)} "
        f"| {_f(r['crack_length_final'], '{:.1f}', 1e3)} | {_f(r['energy_balance_error'], '{:.3%}')} "
        f"| {_f(r['wall_time_s'], '{:.0f}')} |\n"
        for r in rows
    )
    ps = pairs(rows)
    trend = (
        "Crack start at dx = "
        + ", ".join(f"{a['dx'] * 1e3:g}" for a, _ in ps)
        + " mm: "
        + ", ".join(_f(a["t_crack_init"], "{:.0f}", 1e6) for a, _ in ps)
        + " us (notch moved dx/4: "
        + ", ".join(_f(q["t_crack_init"] if q else None, "{:.0f}", 1e6) for _, q in ps)
        + f" us); the paper's beam B, with its Eq. 41 critical energy: {PAPER_B * 1e6:.0f} us."
    )
    judged = claim_rows(judge(rows))
    text = f"""# Notched beam: the crack's initiation time against resolution

Written by `tools/beam_convergence.py` from the runs of `scenes/sweeps/beam_convergence.yaml`:
the scene `notched_beam` (paper Sec. 5.1, Case I: concrete, nu = 0.2, plane strain, the 2D
critical energy, the top centre pushed down at up to 0.065 m/s, 1.0 ms, f64, CPU) as the
paper's beams A, B, C at fixed m = 3 (dx = 2, 1, 0.5 mm), each also with the notch moved right
by dx/4 (`_q`).
{"" if wall is None else f"Wall time of the study: {wall / 60:.0f} min on the machine that ran it."}

Crack start: the crack tracker's first growth from the notch tip (cbpd_taichi/analysis.py).

![initiation against resolution](beam_convergence.png)

{trend}

{head}{body}
## The study's claims

| claim | | measured |
|---|---|---|
{judged}"""
    md.write_text(text)
    return md


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--run", metavar="DIR", help="run the sweep into DIR (finished runs kept), then report")
    g.add_argument("--report", metavar="DIR", help="report the runs found in DIR")
    p.add_argument("--only", nargs="+", default=None, help="these run labels only (e.g. beam_A: a smoke test)")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--out", default=str(OUT_MD), help="the report (.md; .json and .png beside it)")
    a = p.parse_args(argv)
    known = {r.label for r in _load(SWEEP).runs}
    unknown = sorted(set(a.only or ()) - known)
    if unknown:
        print(f"error: --only: no run {unknown} in {SWEEP.name}; its runs: {sorted(known)}", file=sys.stderr)
        return 2
    folder = Path(a.run or a.report)
    wall = run_sweep(folder, quick=False, only=a.only, workers=a.workers, file=SWEEP) if a.run else None
    rows = rows_of(folder, labels=a.only)
    if not rows:
        print(f"error: no finished run of {SWEEP.name} in {folder}", file=sys.stderr)
        return 1
    md = write(rows, Path(a.out), wall=wall)
    for c, ok, fig in judge(rows):
        print(f"{'met    ' if ok else 'NOT MET'} {c}: {fig}")
    print(f"wrote {md}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
