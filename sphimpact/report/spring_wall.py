"""Report section of the gas column on a spring-mounted bottom wall
(docs/METHOD.md §3.7, §5.5): bottom pressure and wall displacement against the
spring-wall piston model, the energy the fluid and the wall exchange, and the
summary of cases/gas_column_1d.GasColumn1D.summary (first two peaks and
recessions, energy balance)."""
from __future__ import annotations

import numpy as np
import pandas as pd

from sphimpact.report.builder import Sweep
from sphimpact.report.common import _esc, _Figures, _html_table


def _series(sweep: Sweep, run) -> dict | None:
    """The run's spring-wall series, model and summary (cached; None without
    a spring-mounted wall)."""
    if "spring" in run.cache:
        return run.cache["spring"]
    d = None
    if run.scene.data.get("wall"):
        from sphimpact.io.store import read_run
        from sphimpact.physics.spring_wall import wall_energy
        ds = read_run(sweep.path / str(run.row["file"]), load=False)
        try:
            sc = run.scene
            t = np.asarray(ds["time"].values, dtype=float)
            s = np.asarray(ds["spring_displacement"].values, dtype=float)
            p0 = float(ds.attrs["p0"])
            ew = wall_energy(sc.data["wall"], p0, s, ds["spring_velocity"].values)
            ef = (ds["kinetic_energy"].values + ds["potential_energy"].values
                  + ds["internal_energy"].values)
            d = {"t": t, "p": np.asarray(ds["probe_pressure"].values[0], dtype=float), "s": s,
                 "p0": p0, "ref": sc.case.spring_model(sc, t), "summary": sc.case.summary(ds, sc),
                 "work": ds["spring_work"].values, "diss": ds["spring_dissipated"].values,
                 "dew": ew - ew[0], "def": ef - ef[0]}
        finally:
            ds.close()
    run.cache["spring"] = d
    return d


def section_spring_wall(sweep: Sweep, runs: list, figs: _Figures) -> str | None:
    runs = [r for r in runs if _series(sweep, r) is not None]
    if not runs:
        return None
    finest = {}
    for r in runs:          # per wall (mass, stiffness, damping): the finest run
        w = r.scene.data["wall"]
        key = (w["mass"], w["stiffness"], w.get("damping", 0.0))
        if key not in finest or r.dx < finest[key].dx:
            finest[key] = r
    fig = figs.figure(8.0, 8.4)
    ax_p, ax_s, ax_e = fig.subplots(3, 1, sharex=True)
    for k, r in enumerate(finest.values()):
        d = _series(sweep, r)
        c = f"C{k % 10}"
        ax_p.plot(d["t"], (d["p"] - d["p0"]) / 1e3, color=c, lw=1.2, label=f"{r.name} (SPH)")
        ax_p.plot(d["t"], (d["ref"].p_b - d["p0"]) / 1e3, color=c, ls="--", lw=1.0,
                  label=f"{r.name} (model)")
        ax_s.plot(d["t"], d["s"] * 1e3, color=c, lw=1.2)
        ax_s.plot(d["t"], d["ref"].s * 1e3, color=c, ls="--", lw=1.0)
        ax_e.plot(d["t"], d["work"] / 1e3, color=c, lw=1.2, label=f"{r.name}: work W on the wall")
        ax_e.plot(d["t"], (d["dew"] + d["diss"]) / 1e3, color=c, ls=":", lw=2.0,
                  label=f"{r.name}: wall energy change + damper D")
        ax_e.plot(d["t"], (d["def"] + d["dew"] + d["diss"]) / 1e3, color=c, ls="-.", lw=1.0,
                  label=f"{r.name}: fluid + wall + D (total change)")
    ax_p.set_ylabel("bottom gauge pressure [kPa]")
    ax_s.set_ylabel("wall displacement [mm]")
    ax_e.set_ylabel("energy [kJ/m²]")
    ax_e.set_xlabel("time [s]")
    for ax in (ax_p, ax_s, ax_e):
        ax.grid(True, alpha=0.3)
    ax_p.legend(fontsize=7)
    ax_e.legend(fontsize=7)
    out = ["<p>The gas column on a spring-mounted bottom wall (docs/METHOD.md &sect;3.7), "
           "finest resolution of each wall: SPH (solid) against the spring-wall piston "
           "model (dashed, &sect;5.5). Bottom: the fluid's work W on the wall equals the "
           "wall's mechanical energy change plus the damper's dissipation (the two curves "
           "coincide); the total change of fluid + wall energy is the scheme's own "
           "dissipation, never positive.</p>",
           figs.save_fig(fig, "spring_wall", "spring-wall column",
                         "Spring-mounted wall: pressure, displacement and energy exchange.")]
    rows = [{"case": r.name, "dx_m": r.dx, **_series(sweep, r)["summary"],
             "wall_s": float(r.row.get("wall_time_s", np.nan))} for r in runs]
    table = pd.DataFrame(rows).sort_values(["case"])
    rel = figs.save_csv(table, "spring_wall_summary")
    out.append(f'<p>Against the model (<a href="{_esc(rel)}">spring_wall_summary.csv</a>): '
               'relative errors of the first two gauge peaks and their times, of the first '
               'two recessions of the wall and their times; the wall balance max|E_w &minus; '
               'E_w0 &minus; (W &minus; D)| / max|W| and the largest rise of the total energy '
               'over the largest kinetic energy.</p>')
    out.append(_html_table(table, {"case": "case", "dx_m": "dx [m]",
                                   "peak1_error": "peak 1", "peak1_time_error": "t1",
                                   "peak2_error": "peak 2", "peak2_time_error": "t2",
                                   "recession1_error": "s 1", "recession1_time_error": "t",
                                   "recession2_error": "s 2", "recession2_time_error": "t",
                                   "wall_balance": "balance", "energy_rise": "E rise",
                                   "wall_s": "wall [s]"}))
    return "\n".join(out)
