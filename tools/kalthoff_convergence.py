"""The Kalthoff-Winkler crack direction against resolution (issue 24, item 3), written to
docs/verification/kalthoff_convergence.md (with .json and .png beside it).

    python tools/kalthoff_convergence.py --run out/kalthoff_convergence   # run the sweep, then report
    python tools/kalthoff_convergence.py --report out/kalthoff_convergence  # report an existing folder
    python tools/kalthoff_convergence.py --run DIR --quick --only m3_dx1 m3_dx1_q --out DIR/kc.md  # smoke test
    python tools/kalthoff_convergence.py --run DIR --only c_eq41 c_any --merge  # add runs to the report

The companions, run into ``DIR_projectile`` and ``DIR_criterion``: the plate struck by the
projectile (``scenes/sweeps/kalthoff_projectile.yaml``) and two other failure criteria at
dx = 1 mm (``scenes/sweeps/kalthoff_criterion.yaml``), both for issue 24 item 8 (where the
branching and the crack from the far edge come from). ``--merge`` starts from the rows of the
committed report's .json and replaces or adds the runs found, so one run can be added or redone
without the whole study.

The runs are those of ``scenes/sweeps/kalthoff_convergence.yaml`` (a sweep: ``--run`` starts
``python -m cbpd_taichi sweep`` on it, which keeps the finished runs of an interrupted study when
it is run into the same folder again). Each run's ``summary.json`` gives, per crack of the crack
analysis (cbpd_taichi/analysis.py, its tracker on its own physical clock):

* the two main cracks: the cracks whose origin is a notch tip (x = 50 mm; lower notch at
  y < 100 mm, upper above). Their direction over the window 5-25 mm from the tip
  (``cracks[].angles``: the total-least-squares line through the crack's particles there,
  ``analysis.window_angle``), as a magnitude in degrees from the notch line (the lower crack
  turns clockwise, the upper one counter-clockwise); the kink at the tip (``angle_deg``); their
  mean and the mirror difference (upper minus lower);
* the crack start (the earlier ``t_init``) and the first branching (``t_branch``) [s];
* the crack from the far edge: a crack that nucleated (no pre-crack origin) at x > 80 mm, the
  first time one appeared [s];
* the dissipated energy per unit thickness [J/m] and its ratio to G_c times the total crack
  length, branches and untracked damage included (``dissipation_per_crack_length``); the energy
  balance error.

What the study claims (issue 24, item 3: the 5-25 mm direction within 3 deg between the two
finest resolutions and within 63-75 deg; mirror cracks within 3 deg of each other) is judged in
the report from the table, not assumed.
"""

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tools"))
from verify import claim_rows  # noqa: E402  (the studies' one claims-table format)

SWEEP = ROOT / "scenes" / "sweeps" / "kalthoff_convergence.yaml"
# the projectile instead of the pushed strip (issue 24, item 8), run into ``<DIR>_projectile``
PROJECTILE = ROOT / "scenes" / "sweeps" / "kalthoff_projectile.yaml"
# the failure criterion varied at dx = 1 mm (issue 24, item 8), run into ``<DIR>_criterion``
CRITERION = ROOT / "scenes" / "sweeps" / "kalthoff_criterion.yaml"
# the companion sweeps: (file, the suffix of their folder beside DIR)
COMPANIONS = ((PROJECTILE, "_projectile"), (CRITERION, "_criterion"))
OUT_MD = ROOT / "docs" / "verification" / "kalthoff_convergence.md"
WINDOW = (0.005, 0.025)  # the direction's window [m] from the tip
NOTCH_TIP_X = 0.05  # [m]
FAR_EDGE_X = 0.08  # a nucleated crack from x beyond this [m] counts as the far-edge crack
BAND = (63.0, 75.0)  # the target band for the 5-25 mm direction [deg]
EXPERIMENT = 70.0  # Kalthoff & Winkler (1988), brittle mode [deg]
TOL_FINEST = 3.0  # [deg] between the two finest resolutions
TOL_MIRROR = 3.0  # [deg] between the mirror cracks


def window_angle(crack: dict, window=WINDOW):
    """The crack's direction [deg] over ``window`` [m] from its origin (None if it has none)."""
    for w in crack.get("angles") or []:
        if all(abs(a - b) < 1e-12 for a, b in zip(w["window_m"], window, strict=True)):
            return w["angle_deg"]
    return None


def main_cracks(summary: dict) -> tuple:
    """(lower, upper): the cracks whose origin is a notch tip, None where there is none."""
    lower = upper = None
    for c in summary.get("cracks") or []:
        if c.get("nucleated") or abs(c["origin"][0] - NOTCH_TIP_X) > 1e-6:
            continue
        if c["origin"][1] < 0.1:
            lower = c
        else:
            upper = c
    return lower, upper


def _mag(a):
    return None if a is None else abs(a)


def row(label: str, summary: dict, note: str = "") -> dict:
    """The study's figures of one run (the module docstring), from its summary.json."""
    lo, up = main_cracks(summary)
    a_lo = _mag(window_angle(lo)) if lo else None
    a_up = _mag(window_angle(up)) if up else None
    k_lo = _mag(lo["angle_deg"]) if lo and lo.get("angle_deg") is not None else None
    k_up = _mag(up["angle_deg"]) if up and up.get("angle_deg") is not None else None
    both = [a for a in (a_lo, a_up) if a is not None]
    kinks = [a for a in (k_lo, k_up) if a is not None]
    starts = [c["t_init"] for c in (lo, up) if c and c.get("t_init") is not None]
    branches = [c["t_branch"] for c in (lo, up) if c and c.get("t_branch") is not None]
    far = [
        c["t_nucleated"]
        for c in summary.get("cracks") or []
        if c.get("nucleated") and c["origin"][0] > FAR_EDGE_X and c.get("t_nucleated") is not None
    ]
    mat = summary.get("material") or {}
    h = summary.get("thickness") or mat.get("thickness")
    e = summary.get("energy") or {}
    return {
        "label": label,
        "note": note,
        "n_particles": summary.get("n_particles"),
        "dx": summary.get("dx"),
        "m": summary.get("m"),
        "angle_lower": a_lo,
        "angle_upper": a_up,
        "angle_mean": sum(both) / len(both) if both else None,
        "mirror_diff": (a_up - a_lo) if a_lo is not None and a_up is not None else None,
        "kink_mean": sum(kinks) / len(kinks) if kinks else None,
        "t_crack_init": min(starts) if starts else None,
        "t_branch": min(branches) if branches else None,
        "t_far_edge": min(far) if far else None,
        "dissipated_per_thickness": (e["dissipated"] / h) if h and e.get("dissipated") is not None else None,
        "dissipation_per_crack_length": summary.get("dissipation_per_crack_length"),
        "energy_balance_error": summary.get("energy_balance_error"),
        "wall_time_s": summary.get("wall_time_s"),
        "status": summary.get("status"),
    }


def rows_of(folder: Path, labels=None, file: Path = SWEEP) -> list:
    """The rows of the runs of the sweep ``file`` found in ``folder`` (sweep-file order)."""
    sys.path.insert(0, str(ROOT))
    from cbpd_taichi import sweep

    sw = sweep.load_sweep(file)
    out = []
    for r in sw.runs:
        if labels and r.label not in labels:
            continue
        p = Path(folder) / r.label / "summary.json"
        if not p.is_file():
            continue
        s = json.loads(p.read_text())
        # the run's lattice spacing and horizon factor from its resolved scene
        scene = _scene_of(Path(folder) / r.label)
        s.setdefault("dx", scene["lattice"]["dx"])
        s.setdefault("m", scene["horizon"]["m"])
        s.setdefault("thickness", scene["material"]["thickness"])
        out.append(row(r.label, s, r.note))
    return out


def _scene_of(run_dir: Path) -> dict:
    import yaml

    return yaml.safe_load((run_dir / "config.yaml").read_text())


# --------------------------------------------------------------------------- judging


def series(rows: list) -> dict:
    """The rows by series: ``fixed_m`` (m = 3; notches as given and moved, by dx),
    ``fixed_delta`` (delta = 3 mm, by m), ``projectile`` (by dx) and ``criterion`` (the other
    failure criteria at dx = 1 mm)."""
    by = {r["label"]: r for r in rows}
    fixed_m = []
    for r in rows:
        if r["label"].startswith("m3_") and not r["label"].endswith("_q"):
            fixed_m.append((r, by.get(r["label"] + "_q")))
    fixed_m.sort(key=lambda p: -p[0]["dx"])
    delta = [
        r
        for r in rows
        if r["label"].startswith("m") and abs(r["dx"] * r["m"] - 0.003) < 1e-9 and not r["label"].endswith("_q")
    ]
    delta.sort(key=lambda r: r["m"])
    projectile = sorted((r for r in rows if r["label"].startswith("p_")), key=lambda r: -r["dx"])
    criterion = [r for r in rows if r["label"].startswith("c_")]
    return {"fixed_m": fixed_m, "fixed_delta": delta, "projectile": projectile, "criterion": criterion}


def judge(rows: list) -> list:
    """(claim, met, figure) of the issue's targets on these rows."""
    out = []
    fm = series(rows)["fixed_m"]
    if len(fm) >= 2:
        a, b = fm[-2][0], fm[-1][0]
        angs = [x["angle_mean"] for x in (a, b)]
        if None not in angs:
            d = abs(angs[1] - angs[0])
            out.append(
                (
                    f"m = 3: the 5-25 mm direction within {TOL_FINEST:g} deg between the two finest "
                    f"resolutions (dx = {a['dx'] * 1e3:g} and {b['dx'] * 1e3:g} mm)",
                    d <= TOL_FINEST,
                    f"{angs[0]:.1f} and {angs[1]:.1f} deg: {d:.1f} deg apart",
                )
            )
            inside = all(BAND[0] <= x <= BAND[1] for x in angs)
            out.append(
                (
                    f"m = 3, the two finest resolutions: within {BAND[0]:g}-{BAND[1]:g} deg",
                    inside,
                    f"{angs[0]:.1f} and {angs[1]:.1f} deg",
                )
            )
    diffs = [
        (r["label"], r["mirror_diff"])
        for r in rows
        if r["mirror_diff"] is not None and not r["label"].startswith(("p_", "c_"))
    ]
    if diffs:
        worst = max(diffs, key=lambda p: abs(p[1]))
        out.append(
            (
                f"mirror cracks within {TOL_MIRROR:g} deg of each other in every run",
                abs(worst[1]) <= TOL_MIRROR,
                f"largest difference {worst[1]:+.1f} deg ({worst[0]})",
            )
        )
    if len(fm) >= 2:
        fine = [
            (x["label"], x["mirror_diff"]) for p in fm[-2:] for x in p if x is not None and x["mirror_diff"] is not None
        ]
        if fine:
            worst = max(fine, key=lambda p: abs(p[1]))
            out.append(
                (
                    f"mirror cracks within {TOL_MIRROR:g} deg of each other at the two finest resolutions "
                    f"(m = 3, notches as given and moved)",
                    abs(worst[1]) <= TOL_MIRROR,
                    f"largest difference {worst[1]:+.1f} deg ({worst[0]})",
                )
            )
    return out


# --------------------------------------------------------------------------- report


OVER_HEAD = (
    "| dx [mm] | load | direction [deg] | crack start [us] | branching [us] | far-edge crack [us] "
    "| dissipated [J/m] | over G_c x length |\n|---:|---|---:|---:|---:|---:|---:|---:|\n"
)


CRIT_HEAD = (
    "| criterion | direction [deg] | crack start [us] | branching [us] | far-edge crack [us] "
    "| dissipated [J/m] | over G_c x length |\n|---|---:|---:|---:|---:|---:|---:|\n"
)


def over_findings(rows: list) -> str:
    """What removes the branching and the far-edge crack, as the rows have it (a sentence per
    fact, counted from the rows, not written in advance)."""
    sr = series(rows)
    study = [r for p in sr["fixed_m"] for r in p if r is not None] + sr["fixed_delta"]
    groups = (
        ("pushed-strip runs (every dx and m)", {r["label"]: r for r in study}.values()),
        ("projectile runs", sr["projectile"]),
        ("runs under another criterion", sr["criterion"]),
    )
    out = []
    for name, rs in groups:
        rs = [r for r in rs if r.get("status") == "ok"]
        if not rs:
            continue
        far = [r for r in rs if r["t_far_edge"] is not None]
        notch = [r for r in rs if r["angle_mean"] is not None]
        out.append(
            f"* {name}: a crack from the far edge in {len(far)} of {len(rs)}"
            + (f" (from {min(r['t_far_edge'] for r in far) * 1e6:.1f} us)" if far else "")
            + f"; cracks from the notch tips in {len(notch)} of {len(rs)}; branching in "
            f"{sum(r['t_branch'] is not None for r in rs)} of {len(rs)}."
        )
    clean = [
        r["label"]
        for _, rs in groups
        for r in rs
        if r.get("status") == "ok" and r["t_far_edge"] is None and r["angle_mean"] is not None
    ]
    out.append(
        "* The experiment shows the two cracks from the notch tips and no crack from the far edge. "
        + (
            f"Runs that reproduce that: {', '.join(clean)}."
            if clean
            else "No run here reproduces that: neither the projectile nor these criteria remove the "
            "far-edge crack within the 90 us."
        )
    )
    return "\n".join(out) + "\n"


def _f(v, fmt="{:.1f}", scale=1.0):
    return "-" if v is None else fmt.format(v * scale)


def figure(rows: list, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sr = series(rows)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for ax in (ax1, ax2):
        ax.axhspan(*BAND, color="0.9", label=f"target {BAND[0]:g}-{BAND[1]:g} deg")
        ax.axhline(EXPERIMENT, color="k", lw=0.8, ls="--", label="experiment, about 70 deg")
        ax.set_ylabel("direction 5-25 mm from the tip [deg]")
    for k, (lab, key, mk) in enumerate((("lower", "angle_lower", "v"), ("upper", "angle_upper", "^"))):
        xs = [p[0]["dx"] * 1e3 for p in sr["fixed_m"]]
        ax1.plot(xs, [p[0][key] for p in sr["fixed_m"]], mk + "-", color=f"C{k}", label=f"{lab} crack")
        q = [(p[1]["dx"] * 1e3, p[1][key]) for p in sr["fixed_m"] if p[1] is not None]
        if q:
            ax1.plot(*zip(*q, strict=True), mk + ":", color=f"C{k}", mfc="none", label=f"{lab}, notches moved dx/4")
        ax2.plot([r["m"] for r in sr["fixed_delta"]], [r[key] for r in sr["fixed_delta"]], mk + "-", color=f"C{k}")
        pr = sr["projectile"]
        if pr:
            ax1.plot(
                [r["dx"] * 1e3 for r in pr], [r[key] for r in pr], mk + "--", color="0.4", label=f"{lab}, projectile"
            )
    ax1.set_xlabel("dx [mm] (m = 3)")
    ax1.invert_xaxis()
    ax2.set_xlabel("m (delta = 3 mm)")
    ax1.set_title("fixed m = 3")
    ax2.set_title("fixed delta = 3 mm")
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
    png = md.with_suffix(".png")
    figure(rows, png)
    head = (
        "| run | dx [mm] | m | particles | lower [deg] | upper [deg] | mean | mirror diff | kink at tip "
        "| crack start [us] | branching [us] | far-edge crack [us] | dissipated [J/m] | over G_c x length "
        "| balance error | wall [s] |\n" + "|---" + "|---:" * 15 + "|\n"
    )
    body = "".join(
        f"| {r['label']} | {r['dx'] * 1e3:g} | {r['m']:g} | {r['n_particles']:,} | {_f(r['angle_lower'])} "
        f"| {_f(r['angle_upper'])} | {_f(r['angle_mean'])} | {_f(r['mirror_diff'], '{:+.1f}')} "
        f"| {_f(r['kink_mean'])} | {_f(r['t_crack_init'], '{:.1f}', 1e6)} | {_f(r['t_branch'], '{:.1f}', 1e6)} "
        f"| {_f(r['t_far_edge'], '{:.1f}', 1e6)} | {_f(r['dissipated_per_thickness'], '{:.0f}')} "
        f"| {_f(r['dissipation_per_crack_length'], '{:.2f}')} | {_f(r['energy_balance_error'], '{:.2%}')} "
        f"| {_f(r['wall_time_s'], '{:.0f}')} |\n"
        for r in rows
    )
    spread = "".join(
        f"| {a['dx'] * 1e3:g} | {_f(a['angle_mean'])} | {_f(q['angle_mean'])} "
        f"| {_f(None if None in (a['angle_mean'], q['angle_mean']) else q['angle_mean'] - a['angle_mean'], '{:+.1f}')} "
        f"| {_f(q['mirror_diff'], '{:+.1f}')} |\n"
        for a, q in series(rows)["fixed_m"]
        if q is not None
    )
    by_dx = {round(p[0]["dx"], 9): p[0] for p in series(rows)["fixed_m"]}
    over = "".join(
        f"| {r['dx'] * 1e3:g} | {kind} | {_f(r['angle_mean'])} | {_f(r['t_crack_init'], '{:.1f}', 1e6)} "
        f"| {_f(r['t_branch'], '{:.1f}', 1e6)} | {_f(r['t_far_edge'], '{:.1f}', 1e6)} "
        f"| {_f(r['dissipated_per_thickness'], '{:.0f}')} | {_f(r['dissipation_per_crack_length'], '{:.2f}')} |\n"
        for pr in series(rows)["projectile"]
        for kind, r in (("pushed strip", by_dx.get(round(pr["dx"], 9))), ("projectile", pr))
        if r is not None
    )
    crit_rows = series(rows)["criterion"]
    ref = by_dx.get(0.001)
    crit = "".join(
        f"| {name} | {_f(r['angle_mean'])} | {_f(r['t_crack_init'], '{:.1f}', 1e6)} "
        f"| {_f(r['t_branch'], '{:.1f}', 1e6)} | {_f(r['t_far_edge'], '{:.1f}', 1e6)} "
        f"| {_f(r['dissipated_per_thickness'], '{:.0f}')} | {_f(r['dissipation_per_crack_length'], '{:.2f}')} |\n"
        for name, r in ([("scene default (m3_dx1)", ref)] if ref and crit_rows else [])
        + [(f"{r['label']}: {r['note'].split(', ')[-1]}", r) for r in crit_rows]
    )
    judged = claim_rows(judge(rows))
    text = f"""# Kalthoff-Winkler: the crack direction against resolution

Written by `tools/kalthoff_convergence.py` from the runs of
`scenes/sweeps/kalthoff_convergence.yaml`{" (QUICK MODE: a smoke test, not the study)" if quick else ""}:
the scene `kalthoff_winkler` (maraging steel, nu = 0.3, the strip between the notches pushed at
32 m/s, plane strain, tension-only failure, 90 us, f64, CPU) at fixed m = 3 (dx = 1 to 0.4 mm),
each also with both notches moved up by dx/4 (`_q`), and at fixed delta = 3 mm (m = 3, 4, 6).
{"" if wall is None else f"Wall time of the study: {wall / 60:.0f} min on the machine that ran it."}

The direction is that of the total-least-squares line through each crack's particles between
5 and 25 mm from its notch tip (`analysis.angle_windows`), in degrees from the notch line; the
kink is the direction at the tip (1.5-3 delta). The experiment: about 70 deg. Far-edge crack:
the first time a crack nucleated at x > 80 mm (the reflected wave at the impacted strip's
opposite edge). Dissipated energy per unit thickness, and over G_c times the total crack length
(branches and untracked damage included): 1 is the energy of the crack faces alone.

![direction against resolution](kalthoff_convergence.png)

{head}{body}
## Run-to-run spread (m = 3): the notches moved up by dx/4

| dx [mm] | mean, notches as given [deg] | moved [deg] | change | mirror diff, moved |
|---:|---:|---:|---:|---:|
{spread}
## Over-fracture: the pushed strip against the projectile

{OVER_HEAD}{over}
## Over-fracture: the failure criterion

At dx = 1 mm, m = 3: the scene's criterion (bonds break in tension only, the critical energy
w_c of G_c), the paper's printed Eq. 41 critical energy (an effective toughness of 0.28 G_c
at h = dx) and bonds that break in compression too (`scenes/sweeps/kalthoff_criterion.yaml`).
A crack from the notch tips has a direction; where none leaves them the row shows "-".

{CRIT_HEAD}{crit}
{over_findings(rows)}
## The issue's targets

| claim | | measured |
|---|---|---|
{judged}"""
    md.write_text(text)
    return md


def run_sweep(folder: Path, *, quick: bool, only=None, workers: int = 1, file: Path = SWEEP) -> float:
    """``python -m cbpd_taichi sweep`` on the sweep ``file`` (or on a copy of it holding the runs
    ``only``, written beside ``folder``) into ``folder``; returns the wall time [s]."""
    import yaml

    if only:
        raw = yaml.safe_load(file.read_text())
        raw["runs"] = [r for r in raw["runs"] if r["label"] in only]
        if not raw["runs"]:
            return 0.0
        folder.parent.mkdir(parents=True, exist_ok=True)
        file = folder.parent / f"{folder.name}.sweep.yaml"
        file.write_text(yaml.safe_dump(raw, sort_keys=False))
    cmd = [sys.executable, "-m", "cbpd_taichi", "sweep", str(file), "--out", str(folder), "--workers", str(workers)]
    if quick:
        cmd.append("--quick")
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, cwd=ROOT)
    return time.perf_counter() - t0


def _labels(file: Path) -> list:
    import yaml

    return yaml.safe_load(file.read_text())["runs"]


def _companion_dir(folder: Path, suffix: str) -> Path:
    return folder.parent / f"{folder.name}{suffix}"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--run", metavar="DIR", help="run the sweep into DIR (finished runs kept), then report")
    g.add_argument("--report", metavar="DIR", help="report the runs found in DIR")
    p.add_argument("--quick", action="store_true", help="the sweep's quick overrides (dx = 2 mm, 40 us)")
    p.add_argument("--only", nargs="+", default=None, help="these run labels only")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--out", default=str(OUT_MD), help="the report (.md; .json and .png beside it)")
    p.add_argument(
        "--merge",
        action="store_true",
        help="start from the rows of the report's .json and replace (or add) the runs found in DIR",
    )
    a = p.parse_args(argv)
    wall = None
    folder = Path(a.run or a.report)
    if a.run:
        files = (SWEEP, *(f for f, _ in COMPANIONS))
        known = {r["label"] for f in files for r in _labels(f)}
        unknown = sorted(set(a.only or ()) - known)
        if unknown:
            print(f"error: --only: no run {unknown} in {', '.join(f.name for f in files)}", file=sys.stderr)
            return 2
        wall = run_sweep(folder, quick=a.quick, only=a.only, workers=a.workers)
        for f, suffix in COMPANIONS:
            wall += run_sweep(_companion_dir(folder, suffix), quick=a.quick, only=a.only, workers=a.workers, file=f)
    rows = rows_of(folder, a.only)
    for f, suffix in COMPANIONS:
        rows += rows_of(_companion_dir(folder, suffix), a.only, f)
    if a.merge:
        js = Path(a.out).with_suffix(".json")
        if not js.is_file():
            print(f"error: --merge: no {js} to merge into", file=sys.stderr)
            return 2
        new = {r["label"] for r in rows}
        old = json.loads(js.read_text())
        rows = [r for r in old["rows"] if r["label"] not in new] + rows
        # the study's wall time: the merged runs' and the earlier ones' (unknown if those are)
        wall = None if wall is None or old.get("wall_s") is None else wall + old["wall_s"]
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
