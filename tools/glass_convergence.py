"""Soda-lime glass branching (Ha & Bobaru 2010) against resolution (issue 24, item 3), written to
docs/verification/glass_convergence.md (with .json and .png beside it).

    python tools/glass_convergence.py --run out/glass_convergence     # run the sweep, then report
    python tools/glass_convergence.py --report out/glass_convergence  # report an existing folder
    python tools/glass_convergence.py --run DIR --quick --only d1_m4 d1_m4_q --out DIR/gc.md  # smoke test

The runs are those of ``scenes/sweeps/glass_convergence.yaml`` (a sweep: ``--run`` starts
``python -m cbpd_taichi sweep`` on it, which keeps the finished runs of an interrupted study when
it is run into the same folder again). Each run's ``summary.json`` gives (the crack analysis,
cbpd_taichi/analysis.py, its tracker on its own physical clock):

* the crack start ``t_crack_init`` [s], the first branching ``t_branch`` [s] and where it
  happened, ``branch_x`` and ``branch_y`` [m] (x from the left edge; the pre-crack tip is at
  x = 50 mm, mid-height y = 20 mm);
* the maximum crack speed ``crack_speed_max`` [m/s] over the summary's ``speed_window`` and its
  ratio to the Rayleigh speed ``c_R``;
* whether the crack reached the right edge by the end, 43 us (its tip at x >= 98 mm);
* the dissipated energy over G_0 times the total crack length, branches and untracked damage
  included (``dissipation_per_crack_length``: 1 is the energy of the crack faces alone), and the
  energy balance error.

What the study claims (issue 24, item 3: the branching position and time against dx, with the
literature's band and the run-to-run spread) is judged in the report from the table, not
assumed: the two finest resolutions of each series agree (branching within 2 mm and 1 us), the
finest run of each series and every run branch inside the literature's 68-72 mm and 21-24 us,
and moving the pre-crack by dx/4 moves the branching point by at most 2 mm.
"""

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
# the Kalthoff study's sweep runner and number format
import kalthoff_convergence as _kc  # noqa: E402

_f = _kc._f
claim_rows = _kc.claim_rows

ROOT = Path(__file__).resolve().parent.parent
SWEEP = ROOT / "scenes" / "sweeps" / "glass_convergence.yaml"
OUT_MD = ROOT / "docs" / "verification" / "glass_convergence.md"
X_BAND = (0.068, 0.072)  # Ha & Bobaru (2010) and the PD codes after them: branching at x [m]
T_BAND = (21.0e-6, 24.0e-6)  # ... at t [s]
TOL_X = 0.002  # [m] between the two finest resolutions of a series, and under a dx/4 shift
TOL_T = 1.0e-6  # [s] between the two finest resolutions of a series
EDGE_X = 0.098  # a crack tip this far right [m] has reached the right edge (x = 100 mm)
DELTA = 0.001  # [m] the fixed-delta series' horizon
M_FIXED = 4  # the fixed-m series' horizon factor


def row(label: str, summary: dict, note: str = "") -> dict:
    """The study's figures of one run (the module docstring), from its summary.json."""
    tips = [c["tip"] for c in summary.get("cracks") or [] if c.get("tip") is not None]
    dx, delta = summary.get("dx"), summary.get("delta")
    c_r, v = summary.get("c_R"), summary.get("crack_speed_max")
    return {
        "label": label,
        "note": note,
        "n_particles": summary.get("n_particles"),
        "dx": dx,
        "m": summary.get("m") or (delta / dx if dx and delta else None),
        "delta": delta,
        "t_crack_init": summary.get("t_crack_init"),
        "t_branch": summary.get("t_branch"),
        "branch_x": summary.get("branch_x"),
        "branch_y": summary.get("branch_y"),
        "crack_speed_max": v,
        "speed_over_c_R": (v / c_r) if v is not None and c_r else None,
        "at_edge": any(t[0] >= EDGE_X for t in tips),
        "dissipation_per_crack_length": summary.get("dissipation_per_crack_length"),
        "energy_balance_error": summary.get("energy_balance_error"),
        "wall_time_s": summary.get("wall_time_s"),
        "status": summary.get("status"),
    }


def _scene_of(run_dir: Path) -> dict:
    import yaml

    return yaml.safe_load((run_dir / "config.yaml").read_text())


def rows_of(folder: Path, labels=None, file: Path = SWEEP) -> list:
    """The rows of the runs of the sweep ``file`` found in ``folder`` (sweep-file order)."""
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
        scene = _scene_of(Path(folder) / r.label)  # the run's resolved scene: dx, m, delta
        s.setdefault("dx", scene["lattice"]["dx"])
        h = scene["horizon"]
        s.setdefault("delta", h.get("delta") or h["m"] * s["dx"])
        out.append(row(r.label, s, r.note))
    return out


# --------------------------------------------------------------------------- judging


def _pairs(rows: list, keep) -> list:
    """[(run, its _q run or None)] of the runs that ``keep`` selects, coarsest first."""
    by = {r["label"]: r for r in rows}
    out = [(r, by.get(r["label"] + "_q")) for r in rows if not r["label"].endswith("_q") and keep(r)]
    return sorted(out, key=lambda p: -p[0]["dx"])


def series(rows: list) -> dict:
    """The rows by series: ``fixed_delta`` (delta = 1 mm, by dx) and ``fixed_m`` (m = 4, by dx),
    each a list of (pre-crack as given, pre-crack moved dx/4) pairs, coarsest first."""
    return {
        "fixed_delta": _pairs(rows, lambda r: abs(r["delta"] - DELTA) < 1e-9),
        "fixed_m": _pairs(rows, lambda r: abs(r["m"] - M_FIXED) < 1e-6),
    }


def _mm(x):
    return f"{x * 1e3:.1f} mm"


def _us(t):
    return f"{t * 1e6:.1f} us"


def judge(rows: list) -> list:
    """(claim, met, figure) of the study's claims on these rows."""
    out = []
    for name, what in (("fixed_delta", f"delta = {DELTA * 1e3:g} mm"), ("fixed_m", f"m = {M_FIXED}")):
        s = series(rows)[name]
        if len(s) < 2:
            continue
        a, b = s[-2][0], s[-1][0]
        res = f"dx = {a['dx'] * 1e3:.3g} and {b['dx'] * 1e3:.3g} mm"
        if None not in (a["branch_x"], b["branch_x"]):
            d = abs(b["branch_x"] - a["branch_x"])
            out.append(
                (
                    f"{what}: the branching position within {TOL_X * 1e3:g} mm between the two finest "
                    f"resolutions ({res})",
                    d <= TOL_X,
                    f"{_mm(a['branch_x'])} and {_mm(b['branch_x'])}: {d * 1e3:.1f} mm apart",
                )
            )
        if None not in (a["t_branch"], b["t_branch"]):
            d = abs(b["t_branch"] - a["t_branch"])
            out.append(
                (
                    f"{what}: the branching time within {TOL_T * 1e6:g} us between the two finest resolutions ({res})",
                    d <= TOL_T,
                    f"{_us(a['t_branch'])} and {_us(b['t_branch'])}: {d * 1e6:.1f} us apart",
                )
            )
    finest = [p[-1][0] for p in series(rows).values() if p]
    for key, band, unit, scale in (("branch_x", X_BAND, "mm", 1e3), ("t_branch", T_BAND, "us", 1e6)):
        got = [(r["label"], r[key]) for r in finest if r[key] is not None]
        if got:
            what = "x" if key == "branch_x" else "t"
            out.append(
                (
                    f"the finest run of each series branches at {what} = {band[0] * scale:g}-{band[1] * scale:g} "
                    f"{unit} (the literature)",
                    all(band[0] <= v <= band[1] for _, v in got),
                    ", ".join(f"{lab} {v * scale:.1f} {unit}" for lab, v in got),
                )
            )
    runs = [r for r in rows if r["branch_x"] is not None]
    if runs:
        xs = [r["branch_x"] for r in runs]
        out.append(
            (
                f"every run branches at x = {X_BAND[0] * 1e3:g}-{X_BAND[1] * 1e3:g} mm (the literature)",
                all(X_BAND[0] <= x <= X_BAND[1] for x in xs),
                f"{_mm(min(xs))} to {_mm(max(xs))}",
            )
        )
    runs = [r for r in rows if r["t_branch"] is not None]
    if runs:
        ts = [r["t_branch"] for r in runs]
        out.append(
            (
                f"every run branches at t = {T_BAND[0] * 1e6:g}-{T_BAND[1] * 1e6:g} us (the literature)",
                all(T_BAND[0] <= t <= T_BAND[1] for t in ts),
                f"{_us(min(ts))} to {_us(max(ts))}",
            )
        )
    shifts = [
        (a["label"], q["branch_x"] - a["branch_x"])
        for s in series(rows).values()
        for a, q in s
        if q is not None and None not in (a["branch_x"], q["branch_x"])
    ]
    if shifts:
        worst = max(shifts, key=lambda p: abs(p[1]))
        out.append(
            (
                f"moving the pre-crack by dx/4 moves the branching point by at most {TOL_X * 1e3:g} mm",
                abs(worst[1]) <= TOL_X,
                f"largest shift {worst[1] * 1e3:+.1f} mm ({worst[0]})",
            )
        )
    return out


# --------------------------------------------------------------------------- report


def figure(rows: list, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sr = series(rows)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    ax1.axhspan(X_BAND[0] * 1e3, X_BAND[1] * 1e3, color="0.9", label="literature")
    ax2.axhspan(T_BAND[0] * 1e6, T_BAND[1] * 1e6, color="0.9", label="literature")
    for k, (name, lab) in enumerate((("fixed_delta", f"delta = {DELTA * 1e3:g} mm"), ("fixed_m", f"m = {M_FIXED}"))):
        for ax, key, scale in ((ax1, "branch_x", 1e3), (ax2, "t_branch", 1e6)):
            pts = [(a["dx"] * 1e3, a[key] * scale) for a, _ in sr[name] if a[key] is not None]
            if pts:
                ax.plot(*zip(*pts, strict=True), "o-", color=f"C{k}", label=lab)
            q = [(b["dx"] * 1e3, b[key] * scale) for _, b in sr[name] if b is not None and b[key] is not None]
            if q:
                ax.plot(*zip(*q, strict=True), "s:", color=f"C{k}", mfc="none", label=f"{lab}, pre-crack moved dx/4")
    for ax in (ax1, ax2):
        ax.set_xlabel("dx [mm]")
        ax.invert_xaxis()
    ax1.set_ylabel("branching position x [mm]")
    ax2.set_ylabel("branching time [us]")
    ax1.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write(rows: list, md: Path, *, wall: float | None = None, quick: bool = False) -> Path:
    md = Path(md)
    md.parent.mkdir(parents=True, exist_ok=True)
    data = {"rows": rows, "judged": [list(j) for j in judge(rows)], "quick": quick, "wall_s": wall}
    md.with_suffix(".json").write_text(json.dumps(data, indent=1) + "\n")
    figure(rows, md.with_suffix(".png"))
    head = (
        "| run | dx [mm] | m | delta [mm] | particles | crack start [us] | branching [us] | at x [mm] "
        "| at y [mm] | max speed [m/s] | over c_R | at the right edge | over G_0 x length "
        "| balance error | wall [s] |\n" + "|---" + "|---:" * 14 + "|\n"
    )
    body = "".join(
        f"| {r['label']} | {r['dx'] * 1e3:.3g} | {r['m']:.3g} | {r['delta'] * 1e3:.3g} | {r['n_particles']:,} "
        f"| {_f(r['t_crack_init'], '{:.1f}', 1e6)} | {_f(r['t_branch'], '{:.1f}', 1e6)} "
        f"| {_f(r['branch_x'], '{:.1f}', 1e3)} | {_f(r['branch_y'], '{:.1f}', 1e3)} "
        f"| {_f(r['crack_speed_max'], '{:.0f}')} | {_f(r['speed_over_c_R'], '{:.2f}')} "
        f"| {'yes' if r['at_edge'] else 'no'} "
        f"| {_f(r['dissipation_per_crack_length'], '{:.2f}')} | {_f(r['energy_balance_error'], '{:.3%}')} "
        f"| {_f(r['wall_time_s'], '{:.0f}')} |\n"
        for r in rows
    )
    spread = "".join(
        f"| {what} | {a['dx'] * 1e3:.3g} | {_f(a['branch_x'], '{:.1f}', 1e3)} | {_f(q['branch_x'], '{:.1f}', 1e3)} "
        f"| {_f(a['t_branch'], '{:.1f}', 1e6)} | {_f(q['t_branch'], '{:.1f}', 1e6)} "
        f"| {_f(a['t_crack_init'], '{:.2f}', 1e6)} | {_f(q['t_crack_init'], '{:.2f}', 1e6)} |\n"
        for name, what in (("fixed_delta", f"delta = {DELTA * 1e3:g} mm"), ("fixed_m", f"m = {M_FIXED}"))
        for a, q in series(rows)[name]
        if q is not None
    )
    judged = claim_rows(judge(rows))
    trends = "".join(
        f"* {what}, dx = "
        + ", ".join(f"{a['dx'] * 1e3:.3g}" for a, _ in pairs)
        + " mm: branching at x = "
        + ", ".join(_f(a["branch_x"], "{:.1f}", 1e3) for a, _ in pairs)
        + " mm, t = "
        + ", ".join(_f(a["t_branch"], "{:.1f}", 1e6) for a, _ in pairs)
        + " us; crack start "
        + ", ".join(_f(a["t_crack_init"], "{:.2f}", 1e6) for a, _ in pairs)
        + " us.\n"
        for name, what in (("fixed_delta", f"Fixed delta = {DELTA * 1e3:g} mm"), ("fixed_m", f"Fixed m = {M_FIXED}"))
        if (pairs := series(rows)[name])
    )
    text = f"""# Glass branching (Ha & Bobaru 2010): where and when the crack branches, against resolution

Written by `tools/glass_convergence.py` from the runs of
`scenes/sweeps/glass_convergence.yaml`{" (QUICK MODE: a smoke test, not the study)" if quick else ""}:
the scene `glass_branching` (soda-lime glass, CBPD at nu = 0.22, a 2 MPa step traction on the
top and bottom rows, plane stress, the 2D critical energy, 43 us, f64, CPU) at fixed
delta = {DELTA * 1e3:g} mm (m = 3, 4, 5) and at fixed m = {M_FIXED} (dx = 1/3, 1/4, 1/5 mm), each
also with the pre-crack moved up by dx/4 (`_q`).
{"" if wall is None else f"Wall time of the study: {wall / 60:.0f} min on the machine that ran it."}

Branching: the first time the crack tracker sees the crack split (its position is the branch
point). The literature (Ha & Bobaru 2010; PDMATLAB2D and CabanaPD after it): branching at about
x = 68-72 mm, 21-24 us, two branches reaching the right edge. Over G_0 x length: the dissipated
energy over G_0 times the total crack length, branches and untracked damage included.

![branching against resolution](glass_convergence.png)

{trends}
{head}{body}
## Run-to-run spread: the pre-crack moved up by dx/4

| series | dx [mm] | branch x, given [mm] | moved | branch t, given [us] | moved | start, given [us] | moved |
|---|---:|---:|---:|---:|---:|---:|---:|
{spread}
## The study's claims

| claim | | measured |
|---|---|---|
{judged}"""
    md.write_text(text)
    return md


def run_sweep(folder: Path, *, quick: bool, only=None, workers: int = 1, file: Path = SWEEP) -> float:
    """``python -m cbpd_taichi sweep`` on this study's sweep file into ``folder`` (wall time [s])."""
    return _kc.run_sweep(folder, quick=quick, only=only, workers=workers, file=file)


def main(argv=None) -> int:
    import yaml

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--run", metavar="DIR", help="run the sweep into DIR (finished runs kept), then report")
    g.add_argument("--report", metavar="DIR", help="report the runs found in DIR")
    p.add_argument("--quick", action="store_true", help="the sweep's quick overrides (dx = 1 mm, delta = 3 mm)")
    p.add_argument("--only", nargs="+", default=None, help="these run labels only")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--out", default=str(OUT_MD), help="the report (.md; .json and .png beside it)")
    a = p.parse_args(argv)
    known = {r["label"] for r in yaml.safe_load(SWEEP.read_text())["runs"]}
    unknown = sorted(set(a.only or ()) - known)
    if unknown:
        print(f"error: --only: no run {unknown} in {SWEEP.name}; its runs: {sorted(known)}", file=sys.stderr)
        return 2
    folder = Path(a.run or a.report)
    wall = run_sweep(folder, quick=a.quick, only=a.only, workers=a.workers) if a.run else None
    rows = rows_of(folder, a.only)
    if not rows:
        print(f"error: no finished run of {SWEEP.name} in {folder}", file=sys.stderr)
        return 1
    md = write(rows, Path(a.out), wall=wall, quick=a.quick)
    for c, ok, fig in judge(rows):
        print(f"{'met    ' if ok else 'NOT MET'} {c}: {fig}")
    print(f"wrote {md}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
