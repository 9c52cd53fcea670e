#!/usr/bin/python3
"""Writes docs/BENCHMARKS.md from bench/results/*.json and the prose in bench/BENCHMARKS.md.in.

Every figure in the document comes from a JSON file; the template holds @@name@@ placeholders
that the functions below fill. `--check` regenerates into memory and exits 1 with a diff when
docs/BENCHMARKS.md differs (the ctest docs.benchmarks). Standard library only.
"""
import argparse
import difflib
import json
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
RESULTS = os.path.join(HERE, "results")
TEMPLATE = os.path.join(HERE, "BENCHMARKS.md.in")
DOC = os.path.join(ROOT, "docs", "BENCHMARKS.md")
NA = "–"


def load(name):
    path = os.path.join(RESULTS, name)
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)


def missing(name):
    return f"*No results: bench/results/{name} is missing.*"


def f(x, digits=2):
    return NA if x is None else f"{x:.{digits}f}"


def e(x):
    return NA if x is None else f"{x:.1e}"


def g(x):
    """A ratio or a small setting in plain notation: 12, 1.7, 0.98, 0.05."""
    if x is None:
        return NA
    return f"{x:.0f}" if x >= 10 else f"{x:.1f}" if x >= 1 else f"{x:.2g}"


def n(x):
    """Integer with thin-space thousands, as the prose writes them (590 770)."""
    return NA if x is None else f"{int(x):,}".replace(",", " ")


def pct(x, digits=0):
    return NA if x is None else f"{100 * x:.{digits}f} %"


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def load_pair(m):
    a, b = m.get("load_average_start"), m.get("load_average_end")
    return f"{a[0]:.1f} → {b[0]:.1f}" if a and b else NA


# --- machine table ---------------------------------------------------------------------------

ORDER = ["render_error.json", "render_scale.json", "render_complexity.json",
         "render_complexity_5m.json", "render_floor.json", "render_profile.json",
         "render_targets.json", "render_profile_modes.json", "render_tolerance.json",
         "preprocess.json", "eigen.json",
         "io_read.json", "stress.json", "paper_table.json",
         "server_encode.json", "server_latency.json", "live_reduced.json", "live.json",
         "ghosts.json", "peers.json"]


def result_files():
    """Every JSON in bench/results: the known ones in document order, then the rest by name."""
    names = sorted(x for x in os.listdir(RESULTS) if x.endswith(".json"))
    return [x for x in ORDER if x in names] + [x for x in names if x not in ORDER]


def machine_table(data):
    rows = []
    for name in result_files():
        j = data.get(name)
        if j is None:
            continue
        m = j.get("machine", {})
        if "load_average_start" not in m:
            old = j.get("load_average")  # bench_preprocess before the machine facts
            rows.append([f"`{name}`", "not recorded", NA, m.get("cpu", NA),
                         f"{old:.1f} (start)" if old is not None else "not recorded", NA, NA])
            continue
        rows.append([f"`{name}`", m.get("started_utc", NA), m.get("nproc", NA),
                     m.get("cpu_model", NA), load_pair(m), f(m.get("benchmark_wall_s"), 0),
                     f(m.get("benchmark_cpu_s"), 0)])
    text = table(["result", "started (UTC)", "nproc", "CPU", "1-min load start → end",
                  "run wall s", "run CPU s"], rows)
    orphans = [x for x in result_files() if x not in ORDER and not x.startswith("insitu")]
    if orphans:
        text += ("\n\nNo section below describes " + ", ".join(f"`{x}`" for x in orphans)
                 + " yet (bench/report.py has none).")
    return text


# --- rendering -------------------------------------------------------------------------------

def scene_counts(scale, err):
    j = scale or err
    if j is None:
        return "no render results"
    p, t, i = j["particles"], j["thick_particles"], j["inner_particles"]
    return f"{n(p)} particles, {n(t)} thick = {pct(t / p)}, {n(i)} inner spheres"


def error_section(j):
    if j is None:
        return {k: missing("render_error.json") if k != "error_reading" else ""
                for k in ["error_setup", "error_table", "culling_table", "error_reading"]}
    zoom = j.get("zoom")
    if zoom is None:  # older files spell it in the camera string
        m = re.search(r"eye at ([0-9.]+)", j.get("camera", ""))
        zoom = float(m.group(1)) if m else None
    repeat = j.get("repeat", 3)
    setup = (f"{j['width']}×{j['height']}, close view (auto camera, eye at {g(zoom)} of its "
             f"distance); error = |depth − reference depth| / h_avg over pixels both hit; "
             f"reference = all kernels, no culling, step 0.005 h_avg, 40 bisections, double, "
             f"the inner intervals kept ({f(j['reference_cpu_s'])} s CPU here). Time = fastest of "
             f"{repeat} renders, CPU seconds.")
    pts = sorted(j["points"], key=lambda p: (not p["offset_culling"], p["step"], p["bisection"]))
    rows = [["on" if p["offset_culling"] else "off", g(p["step"]), p["bisection"],
             f(p["render_cpu_s"], 3), e(p["median"]), e(p["p99"]),
             pct(p["mismatch_fraction"], 2), f(p["kernels_per_ray"], 1)] for p in pts]
    error_table = table(["culling", "step/h_avg", "bisection", "CPU s", "median", "p99",
                         "one-sided hits", "kernels/ray"], rows)

    def point(step, bis, culling=True):
        for p in pts:
            if p["step"] == step and p["bisection"] == bis and p["offset_culling"] == culling:
                return p
        return None

    pairs = j.get("culling_pairs")
    if pairs:
        crow = []
        for q in pairs:
            on, off = point(q["step"], q["bisection"]), point(q["step"], q["bisection"], False)
            crow.append([g(q["step"]), q["bisection"], f(on["render_cpu_s"], 3),
                         f(off["render_cpu_s"], 3), g(q["cpu_ratio_off_over_on"]),
                         g(q["wall_ratio_off_over_on"])])
        culling_table = table(["step/h_avg", "bisection", "CPU on", "CPU off", "off/on CPU",
                               "off/on wall"], crow)
        ratios = [q["cpu_ratio_off_over_on"] for q in pairs]
        cull = f"offset culling saves a factor {g(min(ratios))}–{g(max(ratios))} (off/on CPU)"
    else:
        culling_table = ("*This file predates the interleaved runs: culling on and off were "
                         "timed one after the other; the ratio appears on the next run.*")
        cull = "offset culling saves the most (see the table)"
    fine_on = [p for p in pts if p["offset_culling"] and p["step"] <= 0.1]
    coarse_on = [p for p in pts if p["offset_culling"] and p["step"] > 0.1]
    cpu_f = [p["render_cpu_s"] for p in fine_on]
    cpu_c = [p["render_cpu_s"] for p in coarse_on]
    k_f = sorted({round(p["kernels_per_ray"], 1) for p in fine_on})
    k_c = sorted({round(p["kernels_per_ray"], 1) for p in coarse_on})
    d = point(0.1, 8)
    b4 = point(0.1, 4)
    coarse = point(0.4, 8)
    fine = point(0.1, 8)
    reading = (
        f"the time follows the kernels gathered per ray (Embree traversal + the ellipsoid "
        f"callback), not the number of samples: with culling, at steps 0.05–0.1 "
        f"({'/'.join(map(str, k_f))} kernels/ray) the step and the bisection count move the "
        f"CPU time only between {f(min(cpu_f), 3)} and {f(max(cpu_f), 3)} s (max/min "
        f"{g(max(cpu_f) / min(cpu_f))}); the coarser steps 0.2–0.4 gather more kernels "
        f"({'/'.join(map(str, k_c))}/ray) and "
        f"take {f(min(cpu_c), 3)}–{f(max(cpu_c), 3)} s; {cull}. "
        f"With ≥ 4 value-weighted (Illinois) iterations at step 0.1 the error reaches float "
        f"resolution (4: median {e(b4['median'])}, p99 {e(b4['p99'])} h_avg; 8: median "
        f"{e(d['median'])}, p99 {e(d['p99'])}); 8 (the default) buys nothing over 4 but costs "
        f"little. Coarse steps lose thin features (droplets): at step 0.4 p99 is "
        f"{e(coarse['p99'])} h_avg and {pct(coarse['mismatch_fraction'], 2)} of the pixels are "
        f"hit by only one image (step 0.1: {pct(fine['mismatch_fraction'], 2)}). Defaults: step "
        f"0.1, 8 iterations, culling 0.5 h_avg.")
    return {"error_setup": setup, "error_table": error_table, "culling_table": culling_table,
            "error_reading": reading}


def scale_section(j):
    keys = ["scale_coverage", "ao_samples", "band_fraction", "scale_ratio_note", "scale_table",
            "scale_kernels", "scale_build"]
    if j is None:
        return {k: missing("render_scale.json") if k == "scale_table" else "" for k in keys}
    runs = j["runs"]
    cov = {}
    for r in runs:
        if "coverage" in r:
            cov.setdefault(r["view"], r["coverage"])
    coverage = ("fluid covers " + ", ".join(f"{pct(c)} of the pixels in `{v}`"
                                            for v, c in cov.items())
                if cov else "the share of pixels covered was not recorded in this file")
    fractions = sorted({r["rendered_fraction"] for r in runs if r.get("extrapolated")})
    band = " / ".join(pct(x, 1) for x in fractions) if fractions else NA
    interleaved = "repeat" in j
    note = (f", rendered interleaved with it ({j['repeat']} rounds over the modes, fastest kept)"
            if interleaved else " (this file predates interleaving: the modes ran one after the "
                                "other, once each)")
    opaque = {(r["view"], r["resolution"]): r["render_cpu_s"] for r in runs
              if r["mode"] == "opaque"}
    rows = []
    for r in runs:
        ratio = r.get("cpu_ratio_to_opaque")
        if ratio is None:
            base = opaque.get((r["view"], r["resolution"]))
            ratio = r["render_cpu_s"] / base if base else None
        res = r["resolution"] + (" *est.*" if r.get("extrapolated") else "")
        rows.append([r["view"], r["mode"], res, f(r["render_s"]), f(r["render_cpu_s"]),
                     f(r["est_idle_2core_s"]), g(ratio), r.get("paper_desktop_s", NA),
                     f(r["kernels_per_ray"], 1)])
    scale_table = table(["view", "mode", "resolution", "wall s (loaded)", "CPU s",
                         "est. idle 2-core s", "× opaque", "paper desktop s", "kernels/ray"],
                        rows)
    k = j["kernels_per_ray"]
    kr = k.get("cpu_ratio_off_over_on")
    same = (f"off/on {g(kr)}, interleaved" if kr is not None
            else f"off/on {g(k['no_culling_cpu_s'] / k['culling_cpu_s'])}, one after the other")
    kernels = (f"Kernels per primary ray at 960×540 (auto view): with offset culling "
               f"{f(k['culling_all_rays'], 1)} over all rays / "
               f"{f(k['culling_rays_with_kernels'], 1)} over rays that gather any; naive all-hit "
               f"{f(k['no_culling_all_rays'], 1)} / {f(k['no_culling_rays_with_kernels'], 1)}; "
               f"render CPU {f(k['culling_cpu_s'])} s vs {f(k['no_culling_cpu_s'])} s ({same}).")
    build = (f"Scene build (Embree BVHs, high quality, Morton-ordered records): "
             f"{f(j['scene_build_s'])} s wall for {n(j['thick_particles'])} ellipsoids + "
             f"{n(j['inner_particles'])} spheres")
    if "model_build" in j:
        mb = j["model_build"]
        build += (f"; the model was generated and preprocessed in the same run "
                  f"(preprocess {f(mb['preprocess_s'])} s wall, {f(mb['preprocess_cpu_s'])} s CPU)")
    build += "."
    ao = j.get("ao_samples", 16)  # the RenderConfig default when the file predates the field
    return {"scale_coverage": coverage, "ao_samples": ao, "band_fraction": band,
            "scale_ratio_note": note, "scale_table": scale_table, "scale_kernels": kernels,
            "scale_build": build}


def complexity_section(j, j5):
    keys = ["complexity_setup", "complexity_table", "complexity_reading"]
    if j is None:
        return {k: missing("render_complexity.json") if k == "complexity_table" else ""
                for k in keys}
    pts = [(p, "") for p in j["points"]]
    if j5 is not None:
        pts += [(p, " †") for p in j5["points"]]
    pts.sort(key=lambda q: q[0]["particles"])
    rows = []
    for p, mark in pts:
        o, t = p["modes"]["opaque"], p["modes"]["transparent"]
        ratio = p.get("cpu_ratio_transparent_over_opaque")
        pre_cpu = p.get("model_build", {}).get("preprocess_cpu_s")
        rows.append([n(p["particles"]) + mark, n(p["thick_particles"]),
                     f(p["preprocess_s"], 1) + (f" / {f(pre_cpu, 1)}" if pre_cpu else ""),
                     f(o["render_cpu_s"], 3), f(o["est_idle_2core_s"], 3),
                     f(o["kernels_per_ray"], 2), f(t["render_cpu_s"], 3),
                     f(t["est_idle_2core_s"], 3),
                     g(ratio) if ratio is not None else g(t["render_cpu_s"] / o["render_cpu_s"])])
    tbl = table(["particles", "thick", "preprocess s (wall / CPU)", "opaque CPU s",
                 "opaque est. idle 2-core s", "kernels/ray", "transparent CPU s",
                 "transparent est. s", "transparent / opaque"], rows)
    interleaved = "repeat" in j
    setup = (f"{j['width']}×{j['height']}, auto view, best of {j.get('repeat', 3)}"
             + (", opaque and transparent interleaved; each model generated and preprocessed "
                "in the run" if interleaved else
                " (this file predates interleaving: opaque then transparent, and the "
                "preprocessing times come from the run that filled the old /tmp model cache)"))
    cpu = [p["modes"]["opaque"]["render_cpu_s"] for p, _ in pts]
    reading = (f"Opaque render CPU time stays between {f(min(cpu), 3)} and {f(max(cpu), 3)} s "
               f"(max/min {g(max(cpu) / min(cpu))}) from {n(pts[0][0]['particles'])} to "
               f"{n(pts[-1][0]['particles'])} particles at a fixed image: the kernels a ray "
               f"gathers depend on the image-space structure, not the particle count (paper §6).")
    if j5 is not None:
        m5 = j5.get("machine", {})
        load = (f"load {load_pair(m5)}" if "load_average_start" in m5
                else "its load was not recorded")
        reading += (f" † run separately (`bench_render_complexity --particles 5000000 --repeat "
                    f"{j5.get('repeat', 2)} --out bench/results/render_complexity_5m.json`; "
                    f"{load}), so its preprocessing wall time is not comparable with the other "
                    f"rows.")
    return {"complexity_setup": setup, "complexity_table": tbl, "complexity_reading": reading}


def target_section(scale, err, cplx, j5):
    if scale is None:
        target = "Target: 960×540 opaque at 10 fps (0.1 s) on 2 cores."
    else:
        def cpu(view):
            for r in scale["runs"]:
                if (r["view"], r["mode"], r["resolution"]) == (view, "opaque", "960x540"):
                    return r["render_cpu_s"]
            return None

        a, c = cpu("auto"), cpu("close")
        target = (f"Target: 960×540 opaque at 10 fps (0.1 s) on 2 cores. Measured: "
                  f"{f(a)} CPU-s per frame on the auto view → ~{f(a / 2)} s on two idle cores "
                  f"(≈ {f(2 / a, 1)} fps); {f(c)} CPU-s on the close view "
                  f"(≈ {f(2 / c, 1)} fps). "
                  + ("Not at the target." if a / 2 > 0.1 else "At the target on the auto view."))
    costs = []
    for name, j in [("bench_render_error", err), ("bench_render_scale", scale),
                    ("bench_render_complexity", cplx), ("bench_render_complexity (5 M)", j5)]:
        m = (j or {}).get("machine", {})
        if "benchmark_cpu_s" in m:
            costs.append(f"`{name}` {f(m['benchmark_cpu_s'], 0)} CPU-s, "
                         f"{f(m['benchmark_wall_s'], 0)} s wall at load {load_pair(m)}")
        elif j is not None:
            costs.append(f"`{name}` not recorded (older run)")
    return {"target": target, "render_cost": "; ".join(costs) + "." if costs else NA}


# --- against the floor (bench_render_floor, bench/render_profile.py) -------------------------

SCENE_NAMES = {"splishsplash": "SPlisHSPlasH frame", "dam_break": "dam break"}


def profile_table(prof, name, column):
    """bench/render_profile.py's shares: a row per category, a column per run (named by
    column(run))."""
    if prof is None:
        return missing(name)
    cats = []
    for r in prof["runs"]:
        for c in r["shares_percent"]:
            if c not in cats:
                cats.append(c)
    rows = [[c] + [f(r["shares_percent"][c], 1) + " %" if c in r["shares_percent"] else NA
                   for r in prof["runs"]] for c in cats]
    return table(["share of the render"] + [column(r) for r in prof["runs"]], rows)


def floor_section(j, prof):
    keys = ["floor_setup", "floor_table", "floor_error_table", "floor_build_table",
            "floor_adaptive_table", "floor_profile_table", "floor_reading"]
    if j is None:
        return {k: missing("render_floor.json") if k == "floor_table" else "" for k in keys}
    scenes = j["scenes"]
    base = j.get("baseline")

    def view_text(S):
        out = []
        for R in S["renders"]:
            if R["size"] == S["renders"][0]["size"]:
                out.append(f"{R['view']} {pct(R['ours']['coverage'])}"
                           + (f" (eye at {g(R['zoom'])})" if R["view"] != "auto" else ""))
        return ", ".join(out)

    models = "; ".join(
        f"{SCENE_NAMES.get(S['scene'], S['scene'])}: {n(S['model']['particles'])} particles, "
        f"{n(S['model']['thick'])} thick, {n(S['model']['inner'])} inner, fluid pixels "
        + view_text(S) for S in scenes)
    setup = (f"`bench_render_floor`: the shared SPlisHSPlasH frame (`../shared/data`, h = 0.04) "
             f"and `generate_dam_break(586000, seed 1)`, each preprocessed in the run ({models}). "
             f"Views: `auto` = `Camera::frame`; `close` = the auto camera's direction aimed at "
             f"the fluid's centre of mass, the eye at the given fraction of the auto distance. "
             f"The floor: Embree's native spheres (`RTC_GEOMETRY_TYPE_SPHERE_POINT`, radius "
             f"0.5 h, one per particle), first hit only, the same rays, tiles and schedule; its "
             f"BVH at Embree's default quality. \"Before\" = {base or 'none'}, run as a second "
             f"worker process beside today's, interleaved (A B A B, fastest of {j['repeat']} "
             f"rounds). CPU s = the worker's process CPU time during the call (est. idle "
             f"2-core s = CPU / 2).")
    rows, erows, arows = [], [], []
    for S in scenes:
        name = SCENE_NAMES.get(S["scene"], S["scene"])
        for R in S["renders"]:
            o, fl = R["ours"], R["floor"]
            b = R.get("baseline")
            rows.append([name, R["view"], R["size"].replace("x", "×"), f(fl["cpu_s"], 3),
                         f(o["cpu_s"], 3), g(R["ours_over_floor_cpu"]),
                         f(b["cpu_s"], 3) if b else NA, g(R.get("speedup_cpu")),
                         f(o["cpu_s"] / 2, 3), f(o["kernels_per_ray"], 1)])
            a = R["adaptive"]
            ae = R.get("adaptive_error")
            arows.append([name, R["view"], R["size"].replace("x", "×"),
                          pct(a["rays_fraction"]), g(R["adaptive_over_ours_cpu"]),
                          e(ae["median"]) if ae else NA, e(ae["p99"]) if ae else NA,
                          pct(ae["mismatch_fraction"], 2) if ae else NA,
                          f(R["adaptive_colour"]["mean_abs"]) if ae else NA,
                          pct(R["adaptive_colour"]["off_8_fraction"], 2) if ae else NA])
            if "error" in R:
                er, be = R["error"], R.get("baseline_error")
                erows.append([name, R["view"], R["size"].replace("x", "×"), e(er["median"]),
                              e(er["p99"]), pct(er["mismatch_fraction"], 3),
                              e(be["median"]) if be else NA, e(be["p99"]) if be else NA,
                              pct(be["mismatch_fraction"], 3) if be else NA])
    table_ = table(["scene", "view", "size", "floor CPU s", "ours CPU s", "ours / floor",
                    "before CPU s", "speed-up", "ours est. idle 2-core s", "kernels/ray"], rows)
    etable = table(["scene", "view", "size", "median", "p99", "mismatch", "before: median",
                    "p99", "mismatch"], erows)
    atable = table(["scene", "view", "size", "rays traced", "time / default", "median", "p99",
                    "mismatch", "colours: mean abs. difference (of 255)", "pixels > 8/255 off"],
                   arows)
    brows = []
    for S in scenes:
        B = S["build"]
        low = "; ".join(f"{R['view']} {R['size'].replace('x', '×')} {g(R['low_over_ours_cpu'])}"
                        for R in S["renders"])
        brows.append([SCENE_NAMES.get(S["scene"], S["scene"]),
                      n(S["model"]["thick"] + S["model"]["inner"]),
                      f(B["ours"]["cpu_s"], 3), f(B["low"]["cpu_s"], 3), f(B["floor"]["cpu_s"], 3),
                      g(B["ours_over_floor_cpu"]), g(B["low_over_floor_cpu"]),
                      f(B["baseline"]["cpu_s"], 3) if "baseline" in B else NA, low])
    btable = table(["scene", "kernels + spheres", "High CPU s", "Low CPU s", "floor CPU s",
                    "High / floor", "Low / floor", "before CPU s", "Low's render time / High's"],
                   brows)
    ptable = profile_table(prof, "render_profile.json", lambda r: (
        f"{r['build']}, {SCENE_NAMES.get(r['scene'], r['scene'])} "
        f"{'auto' if r['zoom'] == 1 else 'close'} ({f(r['render_cpu_s'], 3)} CPU s)"))
    goals = []
    for S in scenes:
        name = SCENE_NAMES.get(S["scene"], S["scene"])
        for R in S["renders"]:
            if R["size"] == "960x540" or R["view"] == "close":
                goals.append(f"{name} {R['view']} {R['size'].replace('x', '×')} "
                             f"{g(R['ours_over_floor_cpu'])}×")
        goals.append(f"{name} build {g(S['build']['ours_over_floor_cpu'])}× "
                     f"(Low {g(S['build']['low_over_floor_cpu'])}×)")
    reading = ("Ours over the floor (goal ≤ 3× for the renders, ≤ 2× for the build): "
               + "; ".join(goals) + ".")
    return {"floor_setup": setup, "floor_table": table_, "floor_error_table": etable,
            "floor_build_table": btable, "floor_adaptive_table": atable,
            "floor_profile_table": ptable, "floor_reading": reading}


# --- issue 10's targets (bench_render_targets, with render_floor.json and preprocess.json) -----

MODE_NAMES = {"opaque": "opaque", "shadows": "shadows", "ao": "AO + shadows",
              "transparent": "transparent"}


def against(value, limit):
    return NA if value is None else "met" if value <= limit else "not met"


def modes_profile_table(prof):
    """Shares of a render's samples per mode (bench/render_profile.py through the
    bench_render_targets worker, render_profile_modes.json)."""
    return profile_table(prof, "render_profile_modes.json", lambda r: (
        f"{MODE_NAMES.get(r['mode'], r['mode'])}, {SCENE_NAMES.get(r['scene'], r['scene'])} "
        f"{'auto' if r['zoom'] == 1 else 'close'} {r['size'].replace('x', '×')} "
        f"({f(r['render_cpu_s'], 3)} CPU s)"))


def targets_section(j, floor, pre):
    keys = ["targets_setup", "targets_table", "targets_modes_table", "targets_error_table",
            "targets_timestep_table", "targets_memory_table", "targets_reading"]
    if j is None:
        return {k: missing("render_targets.json") if k == "targets_table" else "" for k in keys}
    scenes = {S["scene"]: S for S in j["scenes"]}
    fscenes = {S["scene"]: S for S in (floor or {}).get("scenes", [])}

    def mode_render(sc, mode, size, view="close"):
        return next((R for R in scenes.get(sc, {}).get("modes", [])
                     if R["mode"] == mode and R["size"] == size
                     and R.get("view", "close") == view), None)

    def floor_render(sc, view, size):
        return next((R for R in fscenes.get(sc, {}).get("renders", [])
                     if R["view"] == view and R["size"] == size), None)

    # One row per figure of the table and scene, judged on the idle 2-core estimate
    # (the absolute figures are for two idle cores) and on the CPU ratio to the floor.
    def timing(sample, threads=2):
        return (f"{f(sample['cpu_s'] / threads, 3)} s (CPU {f(sample['cpu_s'], 3)} s, "
                f"wall {f(sample['wall_s'], 3)} s loaded)")

    rows = []
    for sc in ["dam_break", "splishsplash"]:
        name = SCENE_NAMES.get(sc, sc)
        for view, size, limit in [("auto", "960x540", 0.10), ("close", "960x540", 0.10),
                                  ("close", "3840x2160", 1.5)]:
            R = floor_render(sc, view, size)
            if R is None:
                continue
            idle, ratio = R["ours"]["cpu_s"] / 2, R["ours_over_floor_cpu"]
            rows.append([f"opaque {size.replace('x', '×')}, {view} view", name,
                         f"≤ {g(limit)} s, ≤ 3× floor",
                         f"{timing(R['ours'])}; {g(ratio)}× floor",
                         f"{against(idle, limit)} / {against(ratio, 3)}"])
        for mode, size, limit in [("shadows", "960x540", 0.2), ("ao", "3840x2160", 10),
                                  ("transparent", "3840x2160", 4)]:
            R = mode_render(sc, mode, size)
            if R is None:
                continue
            idle = R["ours"]["cpu_s"] / 2
            rows.append([f"{MODE_NAMES[mode]} {size.replace('x', '×')}, close view", name,
                         f"≤ {g(limit)} s", timing(R["ours"]), against(idle, limit)])
        if sc in fscenes:
            B = fscenes[sc]["build"]
            M = fscenes[sc]["model"]
            rows.append([f"scene build, {n(M['thick'] + M['inner'])} kernels + spheres", name,
                         "≤ 2× floor's BVH build",
                         f"{timing(B['ours'])}; {g(B['ours_over_floor_cpu'])}× floor",
                         against(B["ours_over_floor_cpu"], 2)])
        T = scenes.get(sc, {}).get("timestep", {}).get("ours")
        if sc == "dam_break" and pre is not None:
            idle = pre["cpu_s"] / pre["threads"]
            rows.append([f"preprocess ({n(pre['particles'])} particles, `preprocess.json`)", name,
                         "≤ 1.0 s", timing({"cpu_s": pre["cpu_s"], "wall_s": pre["total_s"]},
                                           pre["threads"]), against(idle, 1.0)])
        if T is not None:
            P = T["preprocess"]
            # The issue sets these for the 586 k dam break; the other scene's are shown beside.
            own = sc == "dam_break"
            goal = (lambda t: t) if own else (lambda t: f"({t} at 586 k)")
            rows.append([f"preprocess ({n(T['particles'])} particles, the timestep's)", name,
                         goal("≤ 1.0 s"), timing(P, T["threads"]),
                         against(P["cpu_s"] / T["threads"], 1.0) if own else NA])
            rows.append(["new timestep to first 960×540 image", name, goal("≤ 1.2 s"),
                         timing(T["total"]),
                         f"{against(T['total']['cpu_s'] / 2, 1.2)} (wall loaded: "
                         f"{against(T['total']['wall_s'], 1.2)})" if own else NA])
        mem = scenes.get(sc, {}).get("memory")
        if mem is not None:
            per = mem["per_particle"]
            rows.append(["peak memory per particle (preprocess + scene)", name,
                         "report, then halve",
                         f"{f(per['peak_bytes'], 0)} B (preprocess peak "
                         f"{f(per['preprocess_peak_bytes'], 0)} B, scene build peak "
                         f"{f(per['scene_peak_bytes'], 0)} B)", "reported"])
    ttable = table(["figure", "scene", "target", "measured (times: est. idle 2-core s = CPU / "
                    "threads)", "against the target"], rows)

    mrows, erows = [], []
    for S in j["scenes"]:
        name = SCENE_NAMES.get(S["scene"], S["scene"])
        for R in S["modes"]:
            o, b = R["ours"], R.get("baseline")
            view = R.get("view", "close")
            mrows.append([name, view, MODE_NAMES.get(R["mode"], R["mode"]),
                          R["size"].replace("x", "×"), len(o["runs_cpu_s"]), f(o["wall_s"], 3),
                          f(o["cpu_s"], 3), f(o["cpu_s"] / 2, 3), g(R.get("over_opaque_cpu")),
                          f(b["cpu_s"], 3) if b else NA, g(R.get("speedup_cpu")),
                          f(o["kernels_per_ray"], 1), f(o["secondary_per_pixel"], 1),
                          pct(o["coverage"])])
            if "error" in R:
                er, c = R["error"], R["colour"]
                erows.append([name, view, MODE_NAMES.get(R["mode"], R["mode"]),
                              R["size"].replace("x", "×"), e(er["median"]), e(er["p99"]),
                              pct(er["mismatch_fraction"], 3), f(c["mean_abs"]),
                              pct(c["off_8_fraction"], 2), f(R["reference"]["cpu_s"], 1)])
    mtable = table(["scene", "view", "mode", "size", "rounds", "wall s (loaded)", "CPU s",
                    "est. idle 2-core s", "× opaque (CPU)", "before CPU s", "speed-up",
                    "kernels/ray", "secondary rays/pixel", "fluid pixels"], mrows)
    etable = table(["scene", "view", "mode", "size", "depth median", "p99", "mismatch",
                    "colour: mean abs. difference (of 255)", "pixels > 8/255 off",
                    "reference CPU s"], erows)

    trows = []
    for S in j["scenes"]:
        name = SCENE_NAMES.get(S["scene"], S["scene"])
        for label, what in [("ours", "High (default)"), ("low", "Low"), ("baseline", "before")]:
            T = S["timestep"].get(label)
            if T is None:
                continue
            cells = [f"{f(T[k]['wall_s'], 3)} / {f(T[k]['cpu_s'], 3)}"
                     for k in ["preprocess", "scene", "render", "total"]]
            trows.append([name, n(T["particles"]), what] + cells
                         + [f(T["total"]["cpu_s"] / 2, 3), len(T["runs"])])
    tstable = table(["scene", "particles", "build quality", "preprocess wall / CPU s",
                     "scene build", "render", "end to end", "est. idle 2-core s", "rounds"],
                    trows)

    memrows = []
    for S in j["scenes"]:
        M = S.get("memory")
        if M is None:
            continue
        p = S["timestep"]["ours"]["particles"]

        def b(x):
            return f(x / p, 0)

        memrows.append([SCENE_NAMES.get(S["scene"], S["scene"]), n(p), b(M["frame_bytes"]),
                        b(M["preprocess_peak_bytes"]), b(M["preprocess_workspace_peak_bytes"]),
                        b(M["model"]["total"]), b(M["scene_peak_bytes"]),
                        b(M["after_scene_bytes"]), b(M["scene_model_copy_bytes"]),
                        b(M["scene_records"]["total"]),
                        f"{b(M['embree_bytes'])} / {b(M['embree_peak_bytes'])}"])
    memtable = table(["scene", "particles", "the frame (solver's arrays)",
                      "preprocess peak", "of it workspace (peak − model)", "model",
                      "scene build peak (model held)", "held after the scene",
                      "Scene's copy of the model", "Scene's records", "Embree held / peak"],
                     memrows)

    reading = ""
    D = scenes.get("dam_break")
    if D is not None and "memory" in D:
        M = D["memory"]
        p = D["timestep"]["ours"]["particles"]
        rest = (M["after_scene_bytes"] - M["model"]["total"] - M["scene_model_copy_bytes"]
                - M["scene_records"]["total"] - M["embree_bytes"])
        reading = (
            f"Memory, dam break: the peak is preprocessing's, "
            f"{f(M['preprocess_peak_bytes'] / p, 0)} B per particle above the frame, of which "
            f"the workspace is {f(M['preprocess_workspace_peak_bytes'] / p, 0)} B and the model "
            f"it ends with {f(M['model']['total'] / p, 0)} B; the scene build peaks lower, at "
            f"{f(M['scene_peak_bytes'] / p, 0)} B with the model held (as the in-situ engine "
            f"holds it). After the build the process holds the model "
            f"({f(M['model']['total'] / p, 0)} B), the Scene's copy of it "
            f"({f(M['scene_model_copy_bytes'] / p, 0)} B), the Scene's records "
            f"({f(M['scene_records']['total'] / p, 0)} B: 64-byte kernel records, their bounds, "
            f"inner spheres), Embree's BVHs ({f(M['embree_bytes'] / p, 0)} B, "
            f"{f(M['embree_peak_bytes'] / p, 0)} B at the build's peak) and "
            f"{f(rest / p, 0)} B of freed memory the heap keeps and thread-local buffers.")
    modes_reading = []
    for S in j["scenes"]:
        by = {(R["mode"], R["size"]): R for R in S["modes"] if R.get("view", "close") == "close"}
        ao, tr = by.get(("ao", "960x540")), by.get(("transparent", "960x540"))
        op = by.get(("opaque", "960x540"))
        if not (ao and tr and op):
            continue
        modes_reading.append(
            f"{SCENE_NAMES.get(S['scene'], S['scene'])}: AO + shadows {g(ao['over_opaque_cpu'])}× "
            f"opaque ({f(ao['ours']['secondary_per_pixel'], 1)} secondary rays per pixel), "
            f"transparent {g(tr['over_opaque_cpu'])}× ({f(tr['ours']['kernels_per_ray'], 0)} "
            f"kernels per primary ray against {f(op['ours']['kernels_per_ray'], 0)}), its colours "
            f"{pct(tr['colour']['off_8_fraction'], 1)} of the pixels more than 8/255 off the "
            f"reference's" + (f"; speed-up over {j['baseline']}: shadows "
                              f"{g(by[('shadows', '960x540')].get('speedup_cpu'))}×, AO + shadows "
                              f"{g(ao.get('speedup_cpu'))}× (4K "
                              f"{g(by.get(('ao', '3840x2160'), {}).get('speedup_cpu'))}×), "
                              f"transparent {g(tr.get('speedup_cpu'))}×"
                              if j.get("baseline") and ("shadows", "960x540") in by else ""))
    if modes_reading:
        reading = ("The modes at 960×540, close view: " + "; ".join(modes_reading) + ". "
                   + reading)
    threads = j["scenes"][0]["timestep"]["ours"]["threads"]
    setup = (f"`bench_render_targets`"
             + (f", measured on {j['measured']}" if j.get("measured") else "")
             + ": the scenes and views of `bench_render_floor` (close view: same eye fractions). "
             f"Renders: default `RenderConfig` in each mode, fastest of {j['repeat']} rounds, "
             f"one round when the first took more than {g(j['once_above_cpu_s'])} CPU s"
             + (f"; \"before\" = {j['baseline']}, a second worker process beside today's, "
                f"interleaved (A B A B)" if j.get("baseline") else "")
             + ". Error: "
             f"each mode's default image against the reference renderer in the same mode at "
             f"960×540 (depth in h_avg over the pixels both hit, mismatch = pixels hit by only "
             f"one; the depth is the primary hit's, the same ray in every mode, so its error is "
             f"the opaque one; the colours show what each mode's secondary rays and shading "
             f"add). Timestep: a fresh process per round and variant, the particles in memory "
             f"(read or generated, not timed), then `preprocess()` ({threads} threads), `Scene` "
             f"and an opaque 960×540 render of the auto view, end to end; the "
             f"round with the least end-to-end wall time is shown. Memory: one more fresh "
             f"process, resident memory (VmRSS, VmHWM from /proc/self/status) above the frame "
             f"in memory; before each stage the heap is trimmed (`malloc_trim`) and VmHWM reset "
             f"(`/proc/self/clear_refs`), so each peak is that stage's; the holders are counted "
             f"from the arrays' capacities and Embree's memory monitor. Bytes per particle = "
             f"bytes / the frame's particles.")
    return {"targets_setup": setup, "targets_table": ttable, "targets_modes_table": mtable,
            "targets_error_table": etable, "targets_timestep_table": tstable,
            "targets_memory_table": memtable, "targets_reading": reading}


# --- preprocessing, eigen, io ----------------------------------------------------------------

def pre_section(j):
    keys = ["pre_setup", "pre_table", "pre_reading"]
    if j is None:
        return {k: missing("preprocess.json") if k == "pre_table" else "" for k in keys}
    m = j.get("machine", {})
    load = (f"the 1-minute load average {load_pair(m)} (start → end)"
            if "load_average_start" in m else
            f"the 1-minute load average at {f(j.get('load_average'), 1)} at the start")
    setup = (f"`generate_dam_break({n(586000)}, seed 1)`: {n(j['particles'])} particles, "
             f"{n(j['thick_particles'])} thick ({pct(j['thick_fraction'], 1)}, the paper's 49 %), "
             f"{n(j['inner_particles'])} inner, {n(j['boundary_particles'])} boundary, "
             f"{n(j['isolated_particles'])} isolated, {n(j['components'])} components. Best of "
             f"{len(j['runs_total_s'])} runs after a warm-up, {j['threads']} OpenMP threads, "
             f"{m.get('cpu_model', 'the shared 2-core VM')}, {load}.")
    stages = j["preprocess_s"]
    order = [k for k in PIPELINE_ORDER if k in stages] + sorted(set(stages) - set(PIPELINE_ORDER))
    rows = [[k, f(stages[k], 3)] for k in order]
    runs = ", ".join(f(x) for x in j["runs_total_s"])
    cpu = (f"CPU {', '.join(f(x) for x in j['runs_cpu_s'])} s" if "runs_cpu_s" in j
           else f"least CPU {f(j['cpu_s'])} s per run")
    rows.append(["**total**", f"**{f(j['total_s'])}** (runs {runs}; {cpu})"])
    top = sorted(stages.items(), key=lambda kv: -kv[1])[:2]
    idle = j["cpu_s"] / j["threads"]

    def verdict(limit):
        wall = "met" if j["total_s"] <= limit else "not met"
        est = "met" if idle <= limit else "not met"
        return f"{wall} in wall time and {est} on the idle estimate"

    reading = (f"Least CPU time of one run {f(j['cpu_s'])} s → about {f(idle)} s on "
               f"{j['threads']} idle cores (CPU / threads; the stages are parallel but not "
               f"perfectly). Target ≤ {f(j['target_s'], 1)} s (the paper's 4-core figure): "
               f"{verdict(j['target_s'])}; the 1.0 s aim: {verdict(1.0)}. The largest stages "
               f"are {top[0][0]} ({f(top[0][1], 3)} s) and {top[1][0]} ({f(top[1][1], 3)} s).")
    return {"pre_setup": setup, "pre_table": table(["stage", "s"], rows), "pre_reading": reading}


PIPELINE_ORDER = ["grid", "boundary", "regroup", "components", "smoothing", "scaling", "kernels",
                  "density"]

EIGEN_NAMES = {"well_conditioned": "well conditioned", "collinear": "collinear",
               "coplanar": "coplanar", "nearly_equal": "nearly equal eigenvalues",
               "two_equal": "two equal eigenvalues",
               "offset_1e6": "1e6 offsets (relative, units of h)"}


def eigen_section(j):
    keys = ["eigen_count", "eigen_table", "eigen_reading"]
    if j is None:
        return {k: missing("eigen.json") if k == "eigen_table" else "" for k in keys}
    rows = []
    for c in j["cases"]:
        it, di = c["iterative"], c["direct"]
        rows.append([EIGEN_NAMES.get(c["name"], c["name"]), f(it["ns"], 0), f(di["ns"], 0),
                     g(c["time_ratio_iterative_over_direct"]),
                     f(it.get("cpu_ns"), 0), f(di.get("cpu_ns"), 0),
                     g(c.get("cpu_ratio_iterative_over_direct")),
                     f"{it['error']:.0e}", f"{di['error']:.0e}",
                     f"{c['eigen_computeDirect_raw']['error']:.0e}"])
    tbl = table(["case", "iterative ns", "direct ns", "ratio (wall)", "iterative CPU ns",
                 "direct CPU ns", "ratio (CPU)", "error iterative", "error direct",
                 "error raw computeDirect"], rows)
    worst = max(j["cases"], key=lambda c: c["eigen_computeDirect_raw"]["orthogonality"])
    ratios = [c["time_ratio_iterative_over_direct"] for c in j["cases"]]
    cpu = [c["cpu_ratio_iterative_over_direct"] for c in j["cases"]
           if "cpu_ratio_iterative_over_direct" in c]
    spread = f"{g(min(ratios))}–{g(max(ratios))} (wall)" + (
        f", {g(min(cpu))}–{g(max(cpu))} (CPU)" if cpu else "")
    cov = j["offset_1e6_covariance_error"]

    def err(x):
        return "exactly 0" if x == 0 else f"{x:.0e}"

    reading = (f"Raw `computeDirect` loses orthogonality up to "
               f"{worst['eigen_computeDirect_raw']['orthogonality']:.0e} "
               f"({EIGEN_NAMES.get(worst['name'], worst['name'])} input); fluidray "
               f"re-orthonormalises it. The iterative solver is the default although it is slower "
               f"per call, iterative / direct {spread}: the kernels stage is not dominated by "
               f"it. Forming the covariance 1e6 h from the origin in one absolute pass has a "
               f"relative error of {err(cov['naive_absolute_one_pass'])}; relative to the "
               f"particle in units of h (as the pipeline does) "
               f"{err(cov['relative_units_of_h'])}.")
    return {"eigen_count": n(j["matrices_per_case"]), "eigen_table": tbl,
            "eigen_reading": reading}


def io_section(j):
    if j is None:
        return {"io_reading": missing("io_read.json")}
    return {"io_reading": (
        f"`{j['input']}` ({f(j['bytes'] / 1e6, 1)} MB, {n(j['particles'])} particles, legacy "
        f"binary VTK) reads in {f(j['read_s'], 3)} s wall, {f(j['read_cpu_s'], 3)} s CPU "
        f"(fastest of {j['repeat']}, warm page cache): {f(j['mb_per_s'], 0)} MB/s.")}


def tolerance_section(j):
    """The error-bounded mode (bench_render_tolerance): per frame, view and tolerance, the
    settings it chose, its time beside the default's and the error it achieved."""
    if j is None:
        return {"tolerance_table": missing("render_tolerance.json"), "tolerance_reading": ""}
    rows, met, total = [], 0, 0
    for S in j["scenes"]:
        name = SCENE_NAMES.get(S["scene"], S["scene"])
        for V in S["views"]:
            d = V["default"]
            rows.append([name, V["view"], "default", f"{d['settings']['bisection_iterations']}"
                         + (", double" if d["settings"]["precise"] else ""),
                         f(d["cpu_s"], 3), "1", e(d["error"]["median"]), e(d["error"]["p99"]),
                         pct(d["error"]["mismatch_fraction"], 3), NA])
            for P in V["points"]:
                total += 1
                met += 1 if P["met"] else 0
                s = P["settings"]
                rows.append([name, V["view"], e(P["tolerance"]),
                             f"{s['bisection_iterations']}" + (", double" if s["precise"] else ""),
                             f(P["cpu_s"], 3), g(P["over_default_cpu"]), e(P["error"]["median"]),
                             e(P["error"]["p99"]), pct(P["error"]["mismatch_fraction"], 3),
                             "yes" if P["met"] else "**no**"])
    tbl = table(["scene", "view", "tolerance T (h_avg)", "bisections (step 0.1, culling 0.5)",
                 "CPU s", "× default", "depth median", "p99", "mismatch", "p99 ≤ T"], rows)
    pts = [P for S in j["scenes"] for V in S["views"] for P in V["points"]]
    flo = [P["over_default_cpu"] for P in pts if not P["settings"]["precise"]]
    dbl = [P["over_default_cpu"] for P in pts if P["settings"]["precise"]]
    reading = (f"Size {j['size'].replace('x', '×')}, fastest of {j['repeat']} renders, the "
               f"reference rendered once per view. The p99 met the tolerance in {met} of "
               f"{total} cases. The mismatch (pixels only one image hits: thin spray the step "
               f"misses) is not bounded by T and is reported beside it."
               + (f" A loose tolerance buys little: in float the time is "
                  f"{g(min(flo))}–{g(max(flo))}× the default's, because a render's time goes "
                  f"into gathering kernels and not into the bisection (\"Time against error\" "
                  f"above); below float's floor, double precision ray by ray costs "
                  f"{g(min(dbl))}–{g(max(dbl))}×." if flo and dbl else ""))
    return {"tolerance_table": tbl, "tolerance_reading": reading}


def stress_section(j):
    """The stability grid (bench_stress): one row per extreme frame."""
    if j is None:
        return {"stress_table": missing("stress.json"), "stress_reading": ""}
    rows = []
    for c in j["cases"]:
        k, r = c.get("kernels", {}), c.get("render", {})
        err = r.get("error", {})
        if c["outcome"] != "ok" and "thick" not in c:
            rows.append([f"`{c['name']}`", n(c.get("particles")), NA, NA, NA, NA, NA, NA, NA,
                         f"**{c['outcome']}**: {c.get('error', '')}"])
            continue
        sound = "yes" if k.get("sound") and k.get("bounds_finite") else "**no**"
        ratio = k.get("max_axis_ratio")
        rows.append([f"`{c['name']}`", n(c["particles"]),
                     f"{n(c['thick'])} / {n(c['inner'])}",
                     f"{n(c['isolated'])} / {n(c['degenerate_kernels'])}", sound,
                     NA if ratio is None else f"{g(ratio)} ({n(k['at_clamp'])} at k_r)",
                     g(k.get("max_semi_axis_h")),
                     f(c["preprocess_s"], 3),
                     (f"{e(err['median'])} / {e(err['p99'])} / {pct(err['mismatch_fraction'], 2)}"
                      + ("" if r["size"] == j["size"] else f" ({r['size']})") if err else NA),
                     c["outcome"] if c["outcome"] == "ok" else
                     f"**{c['outcome']}**: {c.get('error', '')}"])
    tbl = table(["case", "particles", "thick / inner", "isolated / degenerate",
                 "kernels sound", "max axis ratio", "longest semi-axis / h", "preprocess s",
                 "error median / p99 / mismatch", "outcome"], rows)
    what = "; ".join(f"`{c['name']}`: {c['what']}" for c in j["cases"] if "what" in c)
    reading = [f"Cases: {what}. Error: the default render against the reference renderer, "
               f"auto view, {j['size']} (a smaller size where the case's row says), in units "
               f"of h_avg; k_r = {g(j['k_r'])}; each case in a child process of its own with a "
               f"{j['limit_s']:.0f} s limit."]
    lattice = next((c["scaling_coeffs"][0] for c in j["cases"]
                    if c.get("scaling_fit") == "lattice" and c.get("scaling_coeffs")), None)
    for c in j["cases"]:
        big = c.get("kernels", {}).get("max_semi_axis_h")
        if big is not None and big > 10:
            r = c.get("render", {})
            shown = (f"; the default render shows {pct(r['coverage'], 1)} of the pixels as "
                     f"surface" if "coverage" in r else "")
            reading.append(
                f"`{c['name']}`: every kernel passes the checks, but the largest is "
                f"{g(big)} h long (particle {c['kernels']['largest_kernel']['particle']}): the "
                f"kernel scaling fit took the {c['scaling_fit']} path with k_s = "
                f"{e(c['scaling_coeffs'][0])}"
                + (f" (the lattice fallback is {g(lattice)})" if lattice else "")
                + f"{shown}. Outcome: {c['outcome']}"
                + (f" ({c['error']})" if c["outcome"] != "ok" else "") + ".")
    moved = next((c for c in j["cases"] if "against_unmoved" in c), None)
    if moved:
        a = moved["against_unmoved"]
        reading.append(
            f"`{moved['name']}` against the same frame unmoved, seen by the same camera moved "
            f"back: {pct(a['identical_depth_fraction'], 2)} of the pixels have the same depth "
            f"bit for bit, depth p99 {e(a['depth']['p99'])} and max {e(a['depth']['max'])} "
            f"h_avg, mismatch {pct(a['depth']['mismatch_fraction'], 2)}; G differs by at most "
            f"{e(a['g_max_relative_difference'])} (relative)"
            + (f", {n(a['g_differing_over_1e-6'])} of {n(moved['thick'])} kernels by more "
               f"than 1e-6" if "g_differing_over_1e-6" in a else "")
            + (f"; the constant k_s of the moved frame over the unmoved one's − 1: "
               f"{e(moved['scaling_coeffs'][0] / a['scaling_coeffs_unmoved'][0] - 1)} (the "
               f"scaling sample is drawn by a hash of the position, so moving the frame picks "
               f"other inner particles)"
               if len(a.get("scaling_coeffs_unmoved", [])) == 1
               and len(moved.get("scaling_coeffs", [])) == 1 else "") + ".")
    return {"stress_table": tbl, "stress_reading": "\n\n".join(reading)}


# The paper's Table 1, desktop columns (Intel i7-6700K, 4 cores at 4.0 GHz): particles, thick
# fraction, then [preprocess, opaque, AO + shadows, transparent] in seconds at 4K and at 960x540.
PAPER_TABLE1 = {
    "sloshing": (457000, 0.49, [1.9, 4.9, 56.2, 50.5], [1.9, 0.4, 3.7, 4.8]),
    "dambreak": (586000, 0.49, [2.0, 3.1, 166.4, 28.2], [2.0, 0.3, 10.5, 2.7]),
    "watercrossing": (2153000, 0.79, [10.3, 3.5, 55.9, 27.1], [10.3, 0.3, 3.7, 3.4]),
    "droplet": (3765000, 0.19, [5.2, 6.0, 34.5, 48.2], [5.2, 0.6, 2.4, 4.9]),
    "doubledambreak": (170000000, 0.14, [329.9, 15.0, 202.9, 150.2],
                       [329.9, 6.8, 20.1, 24.8]),
}
PAPER_NAMES = {"sloshing": "Sloshing", "dambreak": "Dam Break", "watercrossing": "Water Crossing",
               "droplet": "Droplet", "doubledambreak": "Double Dam Break"}


def paper_section(j):
    """Table 1 on this machine (bench_paper_table) beside the paper's desktop figures."""
    if j is None:
        return {"paper_table": missing("paper_table.json"), "paper_refine": "",
                "paper_reading": ""}
    nproc = j["machine"].get("nproc", 2)

    def idle(x):  # est. idle wall time on this machine's cores
        return None if x is None else x["cpu_s"] / nproc

    rows, ratios = [], []
    for r in j["scenes"]:
        name = r["scene"]
        pp, pthick, p4k, plow = PAPER_TABLE1[name]
        if "error" in r:
            rows.append([PAPER_NAMES[name], NA, f"**{r['error']}**", NA, NA, NA, NA])
            continue
        def render(w, mode):
            return next((x for x in r["renders"] if x["width"] == w and x["mode"] == mode), None)
        cov = render(960, "opaque")
        label = (f"{PAPER_NAMES[name]}, {n(r['particles'])} ({pct(r['thick_fraction'])} thick; "
                 f"paper {n(pp)}, {pct(pthick)}); fluid on "
                 f"{pct(cov['coverage']) if cov else NA} of the pixels")
        for k, (stage, mode) in enumerate([("Preprocess", None), ("Opaque", "opaque"),
                                           ("AO + Shadows", "ao"),
                                           ("Transparent", "transparent")]):
            ours = ([idle(r["preprocess"])] * 2 if mode is None else
                    [idle(render(3840, mode)), idle(render(960, mode))])
            cells = []
            for o, p in zip(ours, [p4k[k], plow[k]]):
                cells += [f(o), f(p, 1)]
                if o is not None and name != "doubledambreak":
                    ratios.append((stage, o / p))
            rows.append([label if k == 0 else "", stage] + cells)
    tbl = table(["scene, particles (thick)", "", "ours 4K s", "paper 4K s", "ours 960×540 s",
                 "paper 960×540 s"], rows)
    ref = []
    for r in j.get("double_dam_break_refinement", []):
        if "error" in r:
            ref.append([n(r["requested_particles"]), f"**{r['error']}**", NA, NA, NA, NA])
            continue
        op = {x["width"]: idle(x) for x in r["renders"]}
        load = r.get("load_average_end")
        ref.append([n(r["particles"]), pct(r["thick_fraction"]), f(idle(r["preprocess"])),
                    f(op.get(960)), f(op.get(3840)),
                    f"{r['peak_rss_bytes'] / 2**30:.1f} GiB", f(load[0], 1) if load else NA])
    by = {}
    for stage, q in ratios:
        by.setdefault(stage, []).append(q)
    spread = "; ".join(f"{stage} {g(min(v))}–{g(max(v))}×" for stage, v in by.items())
    reading = (f"Ours: est. idle {nproc}-core seconds (process CPU / {nproc}; load average "
               f"{', '.join(f(x, 1) for x in j['machine'].get('load_average_start', []))} at "
               f"the start, {', '.join(f(x, 1) for x in j['machine'].get('load_average_end', []))}"
               f" at the end), every render coloured by speed; the paper's desktop is a 4-core "
               f"i7-6700K at 4.0 GHz. Ours over the paper's, the four scenes at the paper's "
               f"count: {spread}. The Double Dam Break row is at "
               f"{n(next((r.get('particles') for r in j['scenes'] if r['scene'] == 'doubledambreak'), None))} particles, the paper's at 170 M (its "
               f"refinement is below; rows from a later run of `--update` carry their own load at their "
               f"end). The thick fractions are fluidray's own classification of the "
               f"generated frames (no kinds given), which also counts the jittered lattice's "
               f"particles next to a rough boundary: above the paper's in "
               f"{sum(1 for r in j['scenes'] if 'thick_fraction' in r and r['scene'] != 'doubledambreak' and r['thick_fraction'] > PAPER_TABLE1[r['scene']][1] + 0.02)}"
               f" of the four scenes at the paper's count, so our preprocess and render rows "
               f"carry more anisotropic kernels than the paper's.")
    return {"paper_table": tbl,
            "paper_refine": table(["particles", "thick", "preprocess s", "opaque 960×540 s",
                                   "opaque 4K s", "peak memory", "load at end"], ref) if ref else "",
            "paper_reading": reading}


def server_section(j):
    if j is None:
        return {"server_encode": missing("server_encode.json")}
    out = [f"{j['mode']}, {n(j['particles'])} particles, fastest of {j['repeat']} encodes per "
           f"format, the formats of one size timed interleaved in the same run."]
    for size in j["sizes"]:
        rows = []
        for name, v in size["encodings"].items():
            psnr = v.get("psnr_rgb_db")
            rows.append([name, n(v["bytes"]), f(v["bytes_vs_raw"], 3), f(1e3 * v["encode_s"], 2),
                         f(1e3 * v["encode_cpu_s"], 2), f(v["frames_per_s"], 0),
                         f(psnr, 1) if psnr is not None else NA])
        out.append(
            f"{size['width']}×{size['height']} (render {f(size['render_s'])} s wall): PNG level 1 "
            f"encodes {g(size['png_level1_speedup_vs_level6'])}× faster than level 6 for "
            f"{g(size['png_level1_bytes_vs_level6'])}× the bytes; JPEG q80 costs "
            f"{pct(size['jpeg_q80_encode_vs_render'], 2)} of the render.\n\n"
            + table(["encoding", "bytes", "× raw", "encode ms (wall)", "encode ms (CPU)",
                     "frames/s", "PSNR dB"], rows))
    return {"server_encode": "\n\n".join(out)}


def latency_section(j):
    if j is None:
        return {"server_latency": missing("server_latency.json")}
    m = j.get("machine", {})
    out = [f"{n(j['particles'])} particles, {j['transport']}; {j['frames']} frames streamed per "
           f"encoding (frames/s), then {j['steers']} steering changes (JPEG quality "
           f"{j['jpeg_quality']}), each timed from the `set` sent to the first frame that "
           f"reflects it. The server replays one rendered image as fast as it takes it, so the "
           f"figures are its own (encode, copy, transport), not the renderer's; load "
           f"{load_pair(m)}."]
    for size in j["sizes"]:
        rows = [[name, f(v["fps"], 0), f(v["latency_ms_median"], 1), n(v["bytes_mean"]),
                 f(1e3 * v["encode_s_last"], 1)] for name, v in size["encodings"].items()]
        out.append(f"{size['width']}×{size['height']} (the replayed image took "
                   f"{f(size['render_s'])} s to render):\n\n"
                   + table(["encoding", "frames/s", "latency ms (median)", "bytes/frame",
                            "last encode ms"], rows))
    return {"server_latency": "\n\n".join(out)}


def later(r):
    """How much later the full frame comes with a reduced frame first (r: full / full at 1)."""
    if r >= 1.05:
        return f"{pct(r - 1)} later (its render waits for the reduced one)"
    return f"no later beyond the noise (×{g(r)}, although the reduced render comes first)"


def live_reduced_section(j):
    if j is None:
        return {"live_reduced": missing("live_reduced.json")}
    m = j.get("machine", {})
    out = [f"{n(j['particles_generated'])} particles ({j['mode']}), preprocessed once per "
           f"reduced_scale; orbit deltas {j['orbit_deltas']} (seed {j['seed']}); {j['transport']}; "
           f"load {load_pair(m)}, {f(m.get('benchmark_wall_s'), 0)} s wall, "
           f"{f(m.get('benchmark_cpu_s'), 0)} s CPU."]
    for size in j["sizes"]:
        w, h = size["width"], size["height"]
        rows = []
        for q in size["scales"]:
            s = q["reduced_scale"]
            near, bil = q.get("error_nearest"), q.get("error_bilinear")

            def med(d, key, digits, scale=1.0):
                return f(scale * d[key]["median"], digits) if d else NA

            rows.append([
                s if s > 1 else "1 (none)",
                f"{q['reduced_width']}×{q['reduced_height']}" if s > 1 else NA,
                f(q["latency_first_ms"]["median"], 0), f(q["latency_full_ms"]["median"], 0),
                g(q["first_over_full_scale1"]), g(q["full_over_full_scale1"]),
                f(1e3 * q["reduced_render_s"]["median"], 0) if s > 1 else NA,
                f(q["round_cpu_s"]["median"], 2),
                med(near, "mae_rgb", 2, 100), med(near, "psnr_db", 1), med(bil, "psnr_db", 1),
                med(near, "class_diff_fraction", 2, 100), med(bil, "class_diff_fraction", 2, 100)])
        jq = size["jpeg_q80_full"]
        checks = all(q["raw_payload_matches_image"] == size["commands"]
                     and q["full_identical_to_first_scale"] == size["commands"]
                     for q in size["scales"])
        lost = sum(size["commands"] - q["reduced_received"] for q in size["scales"]
                   if q["reduced_scale"] > 1)
        out.append(
            f"{w}×{h}, {size['commands']} orbit deltas per scale, medians:\n\n"
            + table(["reduced_scale", "reduced size", "→ first frame ms", "→ full frame ms",
                     "first / full (scale 1)", "full / full (scale 1)", "reduced render ms",
                     "round CPU s", "MAE % (nearest)", "PSNR dB (nearest)",
                     "PSNR dB (bilinear)", "class differs % (nearest)",
                     "class differs % (bilinear)"], rows)
            + f"\n\nFor scale: JPEG q80 of the full frame has MAE "
            f"{f(100 * jq['mae_rgb']['median'], 2)} %, PSNR {f(jq['psnr_db']['median'], 1)} dB, "
            f"{n(jq['bytes']['median'])} bytes (raw {n(4 * w * h)}). "
            + ("Every full frame arrived byte for byte as the engine published it and was the "
               "same image at every reduced_scale. " if checks else
               "**Some full frames differed between scales or from the published image.** ")
            + (f"{lost} reduced frame(s) were replaced by their full frame before the server "
               f"sent them." if lost else "Every reduced frame reached the client."))
        base = size["scales"][0]
        for q in size["scales"][1:]:
            psnr = q["error_bilinear"]["psnr_db"]["median"]
            out.append(
                f"Reading at {w}×{h}, reduced_scale {q['reduced_scale']}: the first frame "
                f"comes {g(1 / q['first_over_full_scale1'])}× sooner than the full frame "
                f"without reduction ({f(q['latency_first_ms']['median'], 0)} against "
                f"{f(base['latency_full_ms']['median'], 0)} ms) and the full frame "
                f"{later(q['full_over_full_scale1'])}; the reduced frame's PSNR "
                f"{f(psnr, 1)} dB (bilinear) is {f(jq['psnr_db']['median'] - psnr, 1)} dB below "
                f"JPEG q80's.")
    return {"live_reduced": "\n\n".join(out)}


LIVE_NAMES = {"none": "no server", "serve0": "server, 0 clients", "serve1": "server, 1 client",
              "serve10": "server, 10 clients (1 stopped)", "none_async": "no server, --async"}


def live_section(j):
    if j is None:
        return {"live": missing("live.json")}
    m = j.get("machine", {})
    out = [f"`PARTICLES={j['particles']} STEPS={j['steps']} EVERY={j['every']} "
           f"WIDTH={j['width']} HEIGHT={j['height']} REPEAT={j['repeat']}`: {j['mode']}; "
           f"client `{j['client']}`; the variants ran interleaved, {j['repeat']} rounds, each "
           f"figure the median over the rounds; load {load_pair(m)}, "
           f"{f(m.get('benchmark_wall_s'), 0)} s wall, {f(m.get('benchmark_cpu_s'), 0)} s CPU."]
    for r in j["results"]:
        rows = []
        for name in j["variants"]:
            v = r["variants"][name]
            q = r["ratios_against_no_server"].get(name, {})
            one = name == "none"
            rows.append([LIVE_NAMES.get(name, name), f(v["solver_step_s_median"], 4),
                         "1" if one else g(q.get("solver_step_s_median")),
                         f(v["solver_step_s_mean"], 4),
                         "1" if one else g(q.get("solver_step_s_mean")),
                         f(v["step_with_waits_s"], 4),
                         "1" if one else g(q.get("step_with_waits_s")),
                         f(v["frames"], 0), f(v["frames_skipped"], 0),
                         f(v["blocked_s_median"], 3), f(v["preprocess_plus_render_s_median"], 3),
                         f(v["wall_s"], 1), f(v["cpu_s"], 1), f(v["clients_cpu_s"], 1)])
        b = r["blocked"]
        met = b["async_over_frame"] is not None and b["async_over_frame"] <= b[
            "target_async_over_frame"]
        stalled = [x["stalled_client_frames_before_stop"]
                   for x in r["variants"]["serve10"]["repeats"]]
        watcher = [x["client_frames"][0] for x in r["variants"]["serve10"]["repeats"]]
        out.append(
            f"{r['ranks']} rank(s) × {r['threads_per_rank']} thread(s):\n\n"
            + table(["variant", "solver step s (stats median)", "× no server",
                     "mean step s (done line)", "× no server", "step + waits s",
                     "× no server", "frames", "skipped", "blocked_s median",
                     "preprocess + render s", "run wall s", "run CPU s", "clients CPU s"], rows)
            + f"\n\nblocked_s against preprocess + render (medians): synchronous "
            f"{f(b['sync_blocked_s_median'], 3)} / "
            f"{f(b['sync_preprocess_plus_render_s_median'], 3)} s = {g(b['sync_over_frame'])}; "
            f"asynchronous {f(b['async_blocked_s_median'], 4)} / "
            f"{f(b['async_preprocess_plus_render_s_median'], 3)} s = {g(b['async_over_frame'])} "
            f"(target ≤ {g(b['target_async_over_frame'])}: {'met' if met else 'not met'}); "
            f"async / sync blocked_s {g(b['async_over_sync'])}. With 10 clients the first "
            f"watcher received {', '.join(map(str, watcher))} frame(s) per round while the "
            f"stopped one had {', '.join(map(str, stalled))} before its SIGSTOP. Spread of "
            f"the per-round solver step ratios against no server: "
            + "; ".join(f"{LIVE_NAMES.get(k, k)} {g(min(v))}–{g(max(v))}"
                        for k, v in r["solver_step_ratio_per_repeat"].items() if v)
            + ".")
    return {"live": "\n\n".join(out)}


# --- the solver's ghosts ---------------------------------------------------------------------

GHOST_NAMES = {"lists": "solver's lists (no ghosts at 1 rank)",
               "no_lists": "fluidray's search (`--no-neighbours`)",
               "own_halo": "(a) fluidray's own halo (`--no-ghost-ids`)",
               "ghosts_2h": "(b) solver's ghosts at 2 h + shell top-up",
               "wide": "(c) ghosts as wide as asked (`--ghost-width auto`)",
               "wide_no_lists": "(c) without lists (`--no-neighbours`)"}
GHOST_SHORT = {"ghosts_2h": "(b)", "wide": "(c)", "wide_no_lists": "(c) without lists"}


def ghosts_section(j):
    if j is None:
        return {"ghosts": missing("ghosts.json")}
    m = j.get("machine", {})
    out = [f"`PARTICLES={j['particles']} STEPS={j['steps']} EVERY={j['every']} "
           f"REPEAT={j['repeat']} RANKS=\"{' '.join(map(str, j['ranks']))}\"`: "
           f"{n(j['particles_actual'])} particles, {j['width']}×{j['height']}; "
           f"{j['repeat']} interleaved rounds, each figure the median over the rounds of the "
           f"frames after step 0; load {load_pair(m)}, {f(m.get('benchmark_wall_s'), 0)} s "
           f"wall, {f(m.get('benchmark_cpu_s'), 0)} s CPU."]
    for r in j["results"]:
        rows = []
        for name, v in r["variants"].items():
            a = r["own_halo_over_variant"].get(name)
            halo = median_of([x["preprocess_stages_s"].get("halo") for x in v["repeats"]])
            diff = v["image_max_channel_difference"]
            b = v.get("bytes") or {}
            rows.append([GHOST_NAMES.get(name, name), f(v["preprocess_s"], 2),
                         g(a) if a is not None else NA, g(r["variant_over_1_rank"][name]),
                         f(halo, 2), n(v["halo_particles"]), n(v.get("solver_ghosts")),
                         n(b.get("particles")), n(v["bytes_total"]),
                         "yes" if v["neighbours_from_solver"] else "no",
                         "identical" if diff == 0 else f"max {diff}/255",
                         f(v["wall_s"], 0)])
        spread = r.get("own_halo_over_variant_per_repeat", {})
        out.append(
            f"{r['ranks']} rank(s) × {r['threads_per_rank']} thread(s):\n\n"
            + table(["variant", "preprocess s", "× faster than (a)", "× 1 rank", "halo stage s",
                     "halo copies", "of them the solver's", "particle bytes sent",
                     "all bytes sent", "lists used", "image vs 1 rank", "run wall s"], rows)
            + ("\n\nPer round, (a) over each variant: " + "; ".join(
                f"{GHOST_SHORT.get(k, k)} {', '.join(g(x) for x in xs)}"
                for k, xs in spread.items() if k != "own_halo") + "." if spread else ""))
    goal = j["goal"]["wide_over_own_halo_speedup_at_3_ranks"]
    three = next((r for r in j["results"] if r["ranks"] == 3), None)
    if three is not None:
        c = three["own_halo_over_variant"].get("wide")
        met = c is not None and c >= goal
        out.append(f"The issue's goal, (c) at least {g(goal)}× faster than (a) at 3 ranks: "
                   f"{g(c)}×, {'met' if met else 'not met'} on this run." + ghost_reading(three))
    return {"ghosts": "\n\n".join(out)}


def ghost_reading(r):
    """Where (c) gains and loses against (a): the halo stage, the particles sent, the rest."""
    v = r["variants"]
    if "own_halo" not in v or "wide" not in v:
        return ""

    def halo(name):
        return median_of([x["preprocess_stages_s"].get("halo") for x in v[name]["repeats"]])

    ha, hc = halo("own_halo"), halo("wide")
    if ha is None or hc is None:
        return ""
    pa, pc = v["own_halo"]["preprocess_s"], v["wide"]["preprocess_s"]
    ba, bc = (v[k].get("bytes", {}).get("particles") for k in ("own_halo", "wide"))
    return (f" At {r['ranks']} ranks the solver's ghosts spare fluidray "
            f"{n(ba)} → {n(bc)} particle bytes per frame, but its halo stage takes "
            f"{f(ha, 2)} s with its own halo and {f(hc, 2)} s with the solver's ghosts; the "
            f"other stages take {f(pa - ha, 2)} s and {f(pc - hc, 2)} s.")


def median_of(xs):
    xs = sorted(x for x in xs if x is not None)
    if not xs:
        return None
    k = len(xs) // 2
    return xs[k] if len(xs) % 2 else 0.5 * (xs[k - 1] + xs[k])


# --- in situ ---------------------------------------------------------------------------------

def insitu_sections(data):
    names = [x for x in result_files() if x.startswith("insitu")]
    if not names:
        return {"insitu": missing("insitu.json")}
    return {"insitu": "\n\n".join(insitu_section(x, data[x]) for x in names)}


def insitu_section(name, j):
    runs = j["runs"]
    sizes = sorted({r["requested_particles"] for r in runs})
    ranks = sorted({r["ranks"] for r in runs})
    interleaved = "repeat" in j
    m = j.get("machine", {})
    load = f"load {load_pair(m)}" if "load_average_start" in m else "load not recorded"
    setup = (f"Mock SPH dam break through the C ABI, {j['width']}×{j['height']} {j['mode']}, "
             f"{j['steps']} steps visualised every {j['every']}, means over the frames after "
             f"step 0, {load} (`SIZES=\"{' '.join(map(str, sizes))}\" "
             f"RANKS=\"{' '.join(map(str, ranks))}\" STEPS={j['steps']} EVERY={j['every']}"
             + (f" REPEAT={j['repeat']}" if interleaved else "") + " bench/insitu/run.sh`). "
             + (f"Variants ran interleaved, {j['repeat']} rounds; each row is the round with "
                f"the least wall time, \"× 1 rank\" the frame time (preprocess + render + "
                f"gathers) over one rank with the solver's lists. "
                if interleaved else
                "This file predates the interleaved runs (one run per variant, no CPU times); "
                "\"× 1 rank\" is computed from separate runs. ")
             + (f"{max(ranks)} ranks oversubscribe the {m.get('nproc', 2)} cores."
                if max(ranks) > m.get("nproc", 2) else ""))
    ratios = {(q["requested_particles"], q["ranks"], q["solver_lists"]): q
              for q in j.get("ratios", [])}
    rows = []
    for r in runs:
        lists = r.get("solver_lists", "on")
        q = ratios.get((r["requested_particles"], r["ranks"], lists))
        if q is not None:
            ratio = g(q["frame"])
        elif r["ranks"] == 1 and lists == "on":
            ratio = "1"
        else:
            base = next((b for b in runs if b["requested_particles"] == r["requested_particles"]
                         and b["ranks"] == 1 and b.get("solver_lists", "on") == "on"), None)
            ratio = (g((r["preprocess_s"] + r["render_s"] + r["gather_s"]) /
                       (base["preprocess_s"] + base["render_s"] + base["gather_s"]))
                     if base else NA)
        rows.append([n(r["particles"]), f"{r['ranks']} × {r['threads_per_rank']}", lists,
                     f(r["solver_step_s"]), f(r["preprocess_s"]), f(r["render_s"]),
                     f(r["gather_s"]), f(r["frame_over_step"]), ratio,
                     f(r.get("wall_s"), 0), f(r.get("cpu_s"), 0)])
    tbl = table(["particles", "ranks × threads", "solver lists", "solver step s",
                 "preprocess s", "render s", "gathers s", "frame / step", "× 1 rank, lists on",
                 "run wall s", "run CPU s"], rows)
    over = [r["overhead_at_every"] for r in runs if r["overhead_at_every"] is not None]
    thick = ", ".join(f"{n(r['thick_particles'])} thick of {n(r['particles'])}"
                      for r in runs if r["ranks"] == 1 and r.get("solver_lists", "on") == "on")
    reading = (f"A visualised frame costs {f(min(r['frame_over_step'] for r in runs))}–"
               f"{f(max(r['frame_over_step'] for r in runs))} solver steps; at `--every "
               f"{j['every']}` that is {pct(min(over))}–{pct(max(over))} on top of the "
               f"simulation ({thick}: the early dam break is a compact block). \"gathers\" are "
               f"the model all-gather and the pixel gather at rank 0.")
    on = [r for r in runs if r["ranks"] == 1 and r.get("solver_lists") == "on"]
    off = [r for r in runs if r["ranks"] == 1 and r.get("solver_lists") == "off"]
    if on and off:
        parts = []
        for a in on:
            b = next((x for x in off if x["requested_particles"] == a["requested_particles"]),
                     None)
            if b is None:
                continue
            ga = a["preprocess_stages_s"].get("grid")
            gb = b["preprocess_stages_s"].get("grid")
            ratio = a["preprocess_s"] / b["preprocess_s"]
            word = ("cost more than they save" if ratio > 1.05 else
                    "save time" if ratio < 0.95 else "make no difference beyond the noise")
            parts.append(f"at {n(a['particles'])} particles preprocessing takes "
                         f"{f(a['preprocess_s'])} s with the solver's lists and "
                         f"{f(b['preprocess_s'])} s with fluidray's own search "
                         f"(`--no-neighbours`), ratio {g(ratio)}: the lists {word}"
                         + (f"; the grid stage (validating and filtering the rows, or building "
                            f"the grid) {f(ga, 3)} s vs {f(gb, 3)} s" if ga and gb else ""))
        multi = [r for r in runs if r["ranks"] > 1 and "neighbours_from_solver" in r]
        unused = multi and not any(r["neighbours_from_solver"] for r in multi)
        lists = ("What the solver's neighbour lists save (1 rank, interleaved in the same run): "
                 + "; ".join(parts) + ". The mock solver's rows hold every particle within its "
                 "2 h support, of which preprocessing needs the 1.25 h neighbourhood, so "
                 "fluidray validates and filters them."
                 + (" With several ranks the lists were not used (`neighbours_from_solver` "
                    "false; docs/DISTRIBUTION.md)." if unused else ""))
    else:
        lists = ("What the solver's neighbour lists save was not measured in this file; "
                 "`LISTS=\"on off\"` (the default) measures it on one rank, interleaved, on the "
                 "next run.")
    return "\n\n".join([f"### `{name}`", setup, tbl, reading, lists])


# --- driver ----------------------------------------------------------------------------------

# --- peers (bench_peers) -----------------------------------------------------------------------

PEER_NAMES = {"direct": "fluidray direct", "mc": "MC of the same field"}


def peers_section(j):
    """bench_peers: per frame and size, each pipeline's fastest image within a p99 level, and
    per MC spacing the cheapest direct setting at least as accurate (computed by bench_peers)."""
    keys = ["peers_table", "peers_dominance", "peers_reading"]
    if j is None:
        return dict(zip(keys, [missing("peers.json"), "", ""]))
    rows, dom, won, lost, where_not = [], [], 0, 0, []
    for F in j["frames"]:
        name = SCENE_NAMES.get(F["frame"], F["frame"])
        for S in F["sizes"]:
            size = S["size"].replace("x", "×")
            pipes = sorted({k for L in S["best_at_p99"].values() for k in L},
                           key=lambda k: (k != "direct", k != "mc", k))
            for k in pipes:
                cells = []
                for level in ("0.01", "0.1", "1"):
                    b = S["best_at_p99"][level].get(k)
                    cells.append(NA if b is None else
                                 f"{f(b['time_est_s'])} ({f(b['peak_rss_bytes'] / 2**20, 0)} MiB)")
                rows.append([name, size, PEER_NAMES.get(k, k)] + cells)
            for D in S["mc_against_direct"]:
                ok = D["direct_dominates"]
                won += 1 if ok else 0
                lost += 0 if ok else 1
                if not ok:
                    where_not.append(f"{name} {size} at MC spacing {g(D['mc_spacing_rel'])}")
                s = D.get("direct_setting")
                setting = NA if s is None else (
                    f"T {e(s['tolerance'])}" if "tolerance" in s else
                    f"step {g(s['step'])}, {s['bisections']} bis., culling "
                    + ("on" if s["culling"] else "off"))
                dom.append([name, size, g(D["mc_spacing_rel"]), e(D["mc_p99"]),
                            f(D["mc_time_est_s"]), setting, e(D.get("direct_p99")),
                            f(D.get("direct_time_est_s")), g(D.get("speedup")),
                            "yes" if ok else "**no**"])
    tbl = table(["frame", "size", "pipeline", "p99 ≤ 0.01 h: s (peak RSS)", "p99 ≤ 0.1 h",
                 "p99 ≤ 1 h"], rows)
    dtbl = table(["frame", "size", "MC spacing / particle spacing", "MC p99 (h_avg)", "MC s",
                  "cheapest direct with p99 ≤ MC's", "its p99", "its s", "MC s / direct s",
                  "direct dominates"], dom)
    prod = []
    for F in j["frames"]:
        for S in F["sizes"]:
            for k in sorted({p["producer"] for p in S["points"] if p["pipeline"] == "mesh"}):
                ps = [p for p in S["points"] if p.get("producer") == k]
                b = min(ps, key=lambda p: p["error"]["median"])
                prod.append(f"{k} on the {SCENE_NAMES.get(F['frame'], F['frame'])} at "
                            f"{S['size'].replace('x', '×')}: median {e(b['error']['median'])}, "
                            f"p99 {e(b['error']['p99'])}, mismatch "
                            f"{pct(b['error']['mismatch_fraction'], 1)} in {f(b['time_est_s'])} s "
                            f"(grid {g(b.get('spacing_rel'))} × the particle spacing)")
    m = j["machine"]
    reading = ("The producers' meshes reach no p99 level of the table (another surface "
               "definition: isotropic kernels lose the spray and the thin sheets fluidray keeps, "
               "so most of their error is definition, not discretisation); each one's lowest "
               "median: " + "; ".join(prod) + ". " if prod else "")
    reading += (f"Direct ray tracing dominates marching cubes of the same field (a direct setting "
               f"at least as accurate in p99 and no slower) at {won} of {won + lost} MC points"
               + (f"; not at {', '.join(where_not)}." if where_not else ".")
               + " Load (1-min, start → end) of the runs: "
               + ", ".join(load_pair(r) for r in m.get("runs", [m]))
               + f"; {f(m['workers_cpu_s'] / 60, 0)} CPU-min in the workers.")
    return dict(zip(keys, [tbl, dtbl, reading]))


def render():
    data = {name: load(name) for name in result_files()}
    err, scale = data["render_error.json"], data["render_scale.json"]
    cplx, c5 = data["render_complexity.json"], data["render_complexity_5m.json"]
    values = {"machine_table": machine_table(data), "scene_counts": scene_counts(scale, err)}
    values.update(error_section(err))
    values.update(scale_section(scale))
    values.update(complexity_section(cplx, c5))
    values.update(target_section(scale, err, cplx, c5))
    values.update(floor_section(data.get("render_floor.json"), data.get("render_profile.json")))
    values.update(targets_section(data.get("render_targets.json"), data.get("render_floor.json"),
                                  data["preprocess.json"]))
    values.update(pre_section(data["preprocess.json"]))
    values.update(eigen_section(data["eigen.json"]))
    values.update(io_section(data["io_read.json"]))
    values.update(stress_section(data.get("stress.json")))
    values.update(paper_section(data.get("paper_table.json")))
    values.update(tolerance_section(data.get("render_tolerance.json")))
    values.update(peers_section(data.get("peers.json")))
    values["targets_profile_table"] = modes_profile_table(data.get("render_profile_modes.json"))
    values.update(server_section(data.get("server_encode.json")))
    values.update(latency_section(data.get("server_latency.json")))
    values.update(live_reduced_section(data.get("live_reduced.json")))
    values.update(live_section(data.get("live.json")))
    values.update(ghosts_section(data.get("ghosts.json")))
    values.update(insitu_sections(data))
    with open(TEMPLATE) as fh:
        text = fh.read()

    def fill(m):
        key = m.group(1)
        if key not in values:
            sys.exit(f"report: {TEMPLATE} names @@{key}@@, which report.py does not fill")
        return str(values[key])

    return re.sub(r"@@([a-z0-9_]+)@@", fill, text)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=DOC, help="file to write (default docs/BENCHMARKS.md)")
    ap.add_argument("--check", action="store_true",
                    help="compare with --out instead of writing it; exit 1 with a diff if stale")
    a = ap.parse_args()
    text = render()
    if a.check:
        try:
            with open(a.out) as fh:
                current = fh.read()
        except OSError as ex:
            sys.exit(f"report: cannot read {a.out}: {ex}")
        if current != text:
            sys.stdout.writelines(difflib.unified_diff(
                current.splitlines(True), text.splitlines(True), a.out, "generated"))
            print(f"report: {a.out} is stale; run /usr/bin/python3 bench/report.py",
                  file=sys.stderr)
            return 1
        return 0
    with open(a.out, "w") as fh:
        fh.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
