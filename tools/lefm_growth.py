"""LEFM growth load of an edge crack, table for docs/verification/lefm_growth.md.

    python tools/lefm_growth.py [--kinds cbpd_nu0.2 ...] [--dx 2e-3 1.5e-3 1e-3] [--m 3]
                                [--offsets 0 0.25 0.5 0.75] [--out docs/verification]
                                [--report-only]

For each material kind and lattice spacing dx: the single-edge-notched plates of
``tools/verify.py`` (``lefm_growth``), one per tip offset within a cell, loaded
quasi-statically past damage onset until each crack has grown by two horizons; the table
gives per resolution and tip offset the onset and growth loads over the LEFM load, their
mean and spread, and the cost. Results go to OUT/lefm_growth.json (merged with earlier
runs of other (kind, dx)) and the report to OUT/lefm_growth.md; ``--report-only`` rewrites
the report from the json. Only ``main`` starts Taichi.
"""

import argparse
import importlib.util
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _verify():
    spec = importlib.util.spec_from_file_location("cbpd_verify_tool", ROOT / "tools" / "verify.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


BAND = 0.15  # |growth / LEFM - 1|: the band of report.md's LEFM initiation check (verify.BANDS["lefm"])


def m_of(r: dict) -> int:
    """A run's horizon factor m (delta = m dx); the runs before ``--m`` were all m = 3."""
    return int(r.get("m", 3))


def finer_lattices(runs: list, kind: str) -> list:
    """[(m = 3 run, finer run)]: each run of ``kind`` at m > 3 (by m) with the m = 3 run of the
    same horizon, where there is one."""
    out = []
    for r in sorted((r for r in runs if r["kind"] == kind and m_of(r) > 3), key=m_of):
        same = [q for q in runs if q["kind"] == kind and m_of(q) == 3 and abs(q["delta"] - r["delta"]) < 1e-12]
        if same:
            out.append((same[0], r))
    return out


def judge(runs: list) -> list:
    """(claim, met, figure) of the study, per model over its resolutions (coarsest to finest):
    the mean growth load within ``BAND`` of LEFM at every resolution; the growth spread over the
    tip offsets below the onset spread at every resolution; the spread, and the mean's distance
    from LEFM, smaller at the finest resolution than at the coarsest (what convergence to LEFM
    would show), all at m = 3; and, where a finer lattice was run at a horizon of the m = 3
    series, that its growth load is nearer LEFM (what a lattice effect would show)."""
    V = _verify()
    out = []
    for kind in sorted({r["kind"] for r in runs}):
        rs = sorted((r for r in runs if r["kind"] == kind and m_of(r) == 3), key=lambda r: -r["dx"])
        if not rs:
            continue
        lab = V.LABEL[kind]
        dxs = ", ".join(f"{r['dx'] * 1e3:g}" for r in rs)
        means = ", ".join(f"{r['mean_ratio']:.3f}" for r in rs)
        spreads = ", ".join(f"{r['spread']:.3f}" for r in rs)
        out.append(
            (
                f"{lab}: the mean growth load within {BAND:.0%} of LEFM at every resolution (dx = {dxs} mm)",
                all(abs(r["mean_ratio"] - 1) <= BAND for r in rs),
                f"growth / LEFM {means}",
            )
        )
        out.append(
            (
                f"{lab}: the growth load spread over the tip offsets below the onset spread at every resolution",
                all(r["spread"] < r["onset_spread"] for r in rs),
                f"growth spread {spreads}; onset " + ", ".join(f"{r['onset_spread']:.3f}" for r in rs),
            )
        )
        if len(rs) > 1:
            out.append(
                (
                    f"{lab}: the growth spread smaller at the finest resolution than at the coarsest",
                    rs[-1]["spread"] < rs[0]["spread"],
                    f"{spreads} at dx = {dxs} mm",
                )
            )
            out.append(
                (
                    f"{lab}: the mean growth load nearer LEFM at the finest resolution than at the coarsest",
                    abs(rs[-1]["mean_ratio"] - 1) < abs(rs[0]["mean_ratio"] - 1),
                    f"{means} at dx = {dxs} mm",
                )
            )
        for q, r in finer_lattices(runs, kind):
            out.append(
                (
                    f"{lab}: at delta = {r['delta'] * 1e3:g} mm the finer lattice (m = {m_of(r)}) nearer "
                    f"LEFM than m = 3",
                    abs(r["mean_ratio"] - 1) < abs(q["mean_ratio"] - 1),
                    f"growth / LEFM {q['mean_ratio']:.3f} (m = 3, dx = {q['dx'] * 1e3:g} mm) -> "
                    f"{r['mean_ratio']:.3f} (m = {m_of(r)}, dx = {r['dx'] * 1e3:g} mm)",
                )
            )
    return out


def fit_x(rs: list) -> list:
    """delta / a of each run (a: the mean notch length of its plates), coarsest first."""
    rs = sorted(rs, key=lambda r: -r["dx"])
    return [r["delta"] / float(np.mean([row["a"] for row in r["rows"]])) for r in rs]


def extrapolate(rs: list):
    """(r_inf, c) of the least-squares line mean_ratio = r_inf + c delta / a over the runs of one
    model (None with fewer than three resolutions)."""
    if len(rs) < 3:
        return None
    rs = sorted(rs, key=lambda r: -r["dx"])
    c, r_inf = np.polyfit(fit_x(rs), [r["mean_ratio"] for r in rs], 1)
    return float(r_inf), float(c)


def figure(runs: list, path: Path) -> None:
    """Growth and onset load over the LEFM load against dx, each tip offset and the mean."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    V = _verify()
    fig, ax = plt.subplots(figsize=(6, 5))
    ax.axhline(1.0, color="k", lw=0.8, ls="--", label="LEFM")
    for k, kind in enumerate(sorted({r["kind"] for r in runs})):
        rs = sorted((r for r in runs if r["kind"] == kind and m_of(r) == 3), key=lambda r: -r["dx"])
        for r in (r for r in runs if r["kind"] == kind and m_of(r) > 3):
            ax.plot([r["dx"] * 1e3], [r["mean_ratio"]], "D", color="k", label=f"growth, m = {m_of(r)}, mean")
        dxs = [r["dx"] * 1e3 for r in rs]
        for key, mean, mk, name in (
            ("ratio", "mean_ratio", "o", "growth"),
            ("onset_ratio", "onset_mean", "s", "onset"),
        ):
            for r in rs:
                ax.plot(
                    [r["dx"] * 1e3] * len(r["rows"]),
                    [row[key] for row in r["rows"]],
                    mk,
                    color=f"C{k}",
                    mfc="none",
                    ms=4,
                    alpha=0.6,
                )
            ax.plot(
                dxs,
                [r[mean] for r in rs],
                mk + ("-" if name == "growth" else ":"),
                color=f"C{k}",
                label=f"{V.LABEL[kind]}, {name} (mean; open: each tip offset)",
            )
    ax.set_xlabel("dx [mm] (m = 3 unless marked; notch 18 mm in a 60 mm strip)")
    ax.set_ylabel("load / LEFM load")
    ax.invert_xaxis()
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def load_runs(js: Path) -> list:
    """The runs of a lefm_growth.json (a list of runs, or ``{"runs": [...], "judged": [...]}``)."""
    if not js.is_file():
        return []
    d = json.loads(js.read_text())
    return d["runs"] if isinstance(d, dict) else d


def save_runs(runs: list, js: Path) -> None:
    js.write_text(json.dumps({"runs": runs, "judged": [list(j) for j in judge(runs)]}, indent=1))


def write_report(runs: list, out: Path) -> Path:
    V = _verify()
    runs = sorted(runs, key=lambda r: (r["kind"], m_of(r), -r["dx"]))
    L = []
    w = L.append
    w("# LEFM: growth load of an edge crack\n")
    w(
        "The LEFM check of report.md measures *initiation* as damage onset: the load at which the "
        "first bond reaches its critical energy, extrapolated from a linear elastic state. That load "
        "depends on where the notch tip sits within a lattice cell (which bonds the pre-crack cuts "
        "next to the tip): between tip positions within one cell it moves by about 10 %, and the "
        "spread does not shrink on refinement from dx = 2 to 1 mm. Onset is not what LEFM predicts: "
        "K_I = K_Ic is the condition for the crack to *grow*. This page measures growth.\n"
    )
    w("## Set-up\n")
    w(
        f"Single-edge-notched strip, width W = 60 mm, height 2 W, notch from the left edge along "
        f"the mid-line between two particle rows, uniform traction sigma on the top and bottom rows "
        f"(ends free to rotate). Plane strain, E = {V.E_MOD / 1e9:g} GPa, G_c = {V.G_C:g} J/m^2, "
        f"square lattice, horizon delta = {V.M} dx, partial-area families. Notch length "
        f"a = (floor(0.3 W / dx) + f) dx for tip offsets f = 0, 1/4, 1/2, 3/4 of a cell: the "
        f"same offsets at every resolution, one plate per offset, side by side in one simulation "
        f"(no bond joins two plates). LEFM load: sigma_LEFM = K_Ic / (sqrt(pi a) F(a/W)), "
        f"Tada's single-edge-notch F, K_Ic = sqrt(G_c E / (1 - nu^2)); ratios are sigma / "
        f"sigma_LEFM of the plate's own a.\n"
    )
    w("## Loading and the definition of the growth load\n")
    w(
        "Adaptive dynamic relaxation (ADR) finds equilibrium but breaks no bond, so the loading "
        "is quasi-static and incremental:\n\n"
        "1. equilibrium at 0.8 sigma_LEFM (linear); each plate's onset load lam_on = 0.8 / "
        "sqrt(R), R its largest bond energy over w_c; its displacement and traction scaled to "
        "lam_on (exact, nothing has broken yet);\n"
        "2. a load level raises each plate's traction by a step (lam = sigma / sigma_LEFM), then "
        "repeats *relax* (ADR until the free force residual is below res_tol times the applied "
        "force norm) and *break* (every bond whose energy exceeds w_c breaks, by the explicit "
        "solver's own failure test applied to the relaxed state: one step of length 0) until no "
        "bond breaks (a stable crack at this load) or the crack has grown by 2 delta;\n"
        "3. **crack tip**: the point x_tip of the crack line before which every bond crossing "
        "the line is broken (the smallest crossing point of the intact bonds that cross it); it "
        "starts at the notch tip. **Growth load**: lam at the first level at the end of which "
        "x_tip >= a + 2 delta. The threshold lies within one step below it. The plate is then "
        "unloaded;\n"
        "4. to save levels the ladder climbs in coarse steps (0.04) until a first plate "
        "reaches its growth load, then goes back to the checkpoint of the level before and "
        "climbs on in fine steps (0.01): the growth loads are resolved to 0.01.\n\n"
        "Under load control an edge crack in a strip is unstable in LEFM (K_I grows with a at "
        "fixed sigma). Past onset a few bonds break at the tip (a process zone forms; the tip "
        "barely moves), and at one level the crack runs its 2 delta in a few relax/break "
        "cycles. The growth load is that load: where propagation starts, which LEFM predicts "
        "by K_I(a) = K_Ic.\n"
    )
    figure(runs, out / "lefm_growth.png")
    w("![growth and onset load against dx](lefm_growth.png)\n")
    w("## Results\n")
    w("| model | m | dx (mm) | a / delta | f | onset / LEFM | growth / LEFM | (x_tip - a) / delta before the run |")
    w("|---|---|---|---|---|---|---|---|")
    for r in runs:
        for row in r["rows"]:
            pre = [h["growth"] for h in row["history"][:-1]]
            w(
                f"| {V.LABEL[r['kind']]} | {m_of(r)} | {r['dx'] * 1e3:g} | {row['a'] / r['delta']:.2f} "
                f"| {row['f']:g} | "
                f"{row['onset_ratio']:.3f} | {row['ratio']:.3f} | {max(pre) if pre else 0.0:.2f} |"
            )
    w("\nPer resolution (mean and spread = max - min over the tip offsets):\n")
    w(
        "| model | m | dx (mm) | offsets | onset mean | onset spread | growth mean | growth spread "
        "| levels | ADR steps | wall (s) |"
    )
    w("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in runs:
        w(
            f"| {V.LABEL[r['kind']]} | {m_of(r)} | {r['dx'] * 1e3:g} | {len(r['rows'])} | {r['onset_mean']:.3f} | "
            f"{r['onset_spread']:.3f} | {r['mean_ratio']:.3f} | {r['spread']:.3f} | {r['levels']} | "
            f"{r['adr_steps']} | {r['wall_s']:.0f} |"
        )
    w(
        "\nWall times are on a 2-core CPU shared with other jobs (Taichi CPU back end, f64); "
        "levels count the coarse levels thrown away at the checkpoint. res_tol = "
        + ", ".join(sorted({f"{r['res_tol']:g}" for r in runs}))
        + ".\n"
    )
    w("## Findings\n")
    dxs = sorted({r["dx"] for r in runs if m_of(r) == 3}, reverse=True)
    w(
        "* Growth is less sensitive to the tip's place in its cell than onset: per resolution the "
        "growth spread over the offsets is listed beside the onset spread above.\n"
        "* Growth sits above LEFM at every resolution run, and further above it at the finer ones "
        "(the fit below): the crack needs its tip bonds plus the bonds crossing a cell or so ahead "
        "to be at w_c before it runs. The onset mean can be closer to 1 than the growth mean while "
        "being the wrong measure: its scatter is a lattice effect, not toughness.\n"
        "* Before the run the fully cut tip moves by at most a fraction of a cell (the column "
        "above includes the tip's start beyond a, 1/12 to 1/4 of a cell): the growth is "
        "unstable, as LEFM says under load control.\n"
        f"* Resolutions run so far at m = 3: {', '.join(f'{d * 1e3:g} mm' for d in dxs)}. "
        + (
            "Whether the spread shrinks with dx needs the finer runs "
            "(`python tools/lefm_growth.py --dx 1.5e-3 1e-3`, several times the cost of 2 mm per "
            "halving of dx), not yet run.\n"
            if len(dxs) < 3
            else "\n"
        )
    )
    for kind in sorted({r["kind"] for r in runs}):
        m3 = [r for r in runs if r["kind"] == kind and m_of(r) == 3]
        fit = extrapolate(m3)
        if fit:
            r_inf, c = fit
            w(
                f"* {V.LABEL[kind]}: a straight-line fit of the mean growth load against delta / a "
                f"(a / delta = {', '.join(f'{1 / x:.0f}' for x in fit_x(m3))}) "
                f"gives {r_inf:.3f} {'+' if c >= 0 else '-'} {abs(c):.3f} delta / a: at a fixed m = "
                "3 the growth load moves away from LEFM as the notch grows in horizons, towards "
                f"{r_inf:.3f} sigma_LEFM, the load of an effective toughness {r_inf**2:.2f} G_c. The finite "
                "horizon lowers the coarse growth load (a process zone of a fraction of a horizon adds to the "
                "notch), so the coarse runs sit nearer LEFM for the wrong reason; the limit reads as the "
                "lattice's propagation toughness at this m, above the G_c its bonds' w_c is calibrated to "
                "(at dx = 2 mm the level at which a crack runs breaks 1.3-1.7 times the bonds that cross the "
                "line it sweeps; the relax-then-break loading overloads bonds before they break, so that "
                "count is no clean measure).\n"
            )
        for q, r in finer_lattices(runs, kind):
            w(
                f"* {V.LABEL[kind]}: **the excess is the lattice's.** At the same horizon "
                f"(delta = {r['delta'] * 1e3:g} mm) and notch (a / delta = 3), m = {m_of(r)} (dx = "
                f"{r['dx'] * 1e3:g} mm) grows the crack at {r['mean_ratio']:.3f} sigma_LEFM (spread "
                f"{r['spread']:.3f}), against {q['mean_ratio']:.3f} at m = 3 (dx = {q['dx'] * 1e3:g} mm): the "
                f"horizon and the process zone are the same, only the lattice is finer, so the "
                f"{(q['mean_ratio'] - 1) * 100:.0f} % of m = 3 come from the discreteness of its lattice, and "
                "the convergence to LEFM to study is "
                "in m (delta / dx), not in dx at a fixed m. Onset moves the other way (mean "
                f"{q['onset_mean']:.3f} -> {r['onset_mean']:.3f}).\n"
            )
    bad = [r for r in runs if not r["converged"]]
    if bad:
        w(
            "* ADR convergence: in some relax/break cycles after a crack had started to run, "
            "ADR reached its step cap (20000) before res_tol; those cycles belong to the level "
            "at which the crack runs, so they decide how far it has run by the end of the "
            "level, not the level itself. Runs flagged: "
            + ", ".join(f"{V.LABEL[r['kind']]} m = {m_of(r)} dx {r['dx'] * 1e3:g} mm" for r in bad)
            + ".\n"
        )
    judged = judge(runs)
    if judged:
        w("## The study's claims\n")
        w(V.claims_table(judged))
    p = out / "lefm_growth.md"
    p.write_text("\n".join(L) + "\n")
    return p


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--kinds", nargs="+", default=["cbpd_nu0.2"])
    p.add_argument("--dx", nargs="+", type=float, default=[2e-3, 1.5e-3, 1e-3])
    p.add_argument("--offsets", nargs="+", type=float, default=[0.0, 0.25, 0.5, 0.75])
    p.add_argument("--res-tol", type=float, default=1e-3)
    p.add_argument("--m", type=int, default=3, help="horizon factor, delta = m dx (default 3)")
    p.add_argument("--out", default=str(ROOT / "docs" / "verification"))
    p.add_argument("--report-only", action="store_true")
    a = p.parse_args(argv)
    out = Path(a.out)
    js = out / "lefm_growth.json"
    runs = load_runs(js)
    if not a.report_only:
        import cbpd_taichi as cb

        cb.init("cpu", "f64")
        V = _verify()
        V.M = a.m  # the checks' horizon factor (a module constant of tools/verify.py)
        for kind in a.kinds:
            for dx in a.dx:
                t0 = time.time()
                r = V.lefm_growth(kind, dx=dx, offsets=tuple(a.offsets), res_tol=a.res_tol, log=print)
                r["m"] = a.m
                print(
                    f"{kind} dx {dx * 1e3:g} mm: growth {r['mean_ratio']:.3f} +- spread {r['spread']:.3f} "
                    f"({time.time() - t0:.0f} s)",
                    flush=True,
                )
                runs = [q for q in runs if not (q["kind"] == kind and q["dx"] == dx and m_of(q) == a.m)] + [r]
                save_runs(runs, js)
    if a.report_only and runs:
        save_runs(runs, js)  # the judged claims beside the runs
    print(f"wrote {write_report(runs, out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
