#!/usr/bin/env python3
"""Search for a parameter set where the seed's phenomena exist (the `rich` preset).

Screening proxy (cheap): no SFD, forward sweep only, 10 speeds over 8000-16400 rpm, Lyapunov exponents
over 200 settling + 200 accumulated periods (no extension). Candidates are drawn (deterministically,
seeded) over plausible ranges: STE amplitude 5-40 um, TVMS amplitude 10-40 % of the mean stiffness, mesh
damping ratio 0.01-0.1, half backlash 20-100 um, input torque 20-200 N m, SFD clearance 80-250 um.
Candidates that fail validation (e.g. a film closed statically) are listed with the error. The best
candidates (by chaotic points, then Neimark-Sacker / period-doubling events, then non-periodic points)
then get full studies (sfd,none x forward,backward over the [sweep] grid).

Usage: tools/presets/search.py GEARSFD_BINARY OUT_DIR [N_CANDIDATES] [N_FULL]
Prints one JSON line per candidate and a final summary; writes configs and recordings to OUT_DIR.
"""
import json, random, subprocess, sys, time, re
from pathlib import Path

gearsfd, out = sys.argv[1], Path(sys.argv[2])
n_candidates = int(sys.argv[3]) if len(sys.argv) > 3 else 40
n_full = int(sys.argv[4]) if len(sys.argv) > 4 else 3
out.mkdir(parents=True, exist_ok=True)
base = subprocess.run([gearsfd, "params"], capture_output=True, text=True, check=True).stdout

def setkey(text, section, key, value):
    lines, cur, done = text.splitlines(), None, False
    for i, l in enumerate(lines):
        if l.startswith("["):
            cur = l.strip("[]")
        if cur == section and l.startswith(key + " =") and not done:
            lines[i] = f"{key} = {value}"
            done = True
    assert done, (section, key)
    return "\n".join(lines) + "\n"

# defaults of the documented set, for scaling
K0 = (4.0e8, 5.0e8)
C0 = (1.20e3, 2.57e3)  # zeta = 0.05

def candidate(rng):
    return {
        "ste_m": rng.uniform(5e-6, 40e-6),
        "tvms_fraction": rng.uniform(0.10, 0.40),
        "damping_ratio": rng.uniform(0.01, 0.10),
        "half_backlash_m": rng.uniform(20e-6, 100e-6),
        "input_torque_n_m": round(rng.uniform(20.0, 200.0), 1),
        "clearance_m": rng.uniform(80e-6, 250e-6),
    }

def config(c, screening):
    t = base
    t = setkey(t, "mesh", "ste_harmonics_m", f"[[{c['ste_m']:.3e}], [{c['ste_m']:.3e}]]")
    t = setkey(t, "mesh", "stiffness_harmonics_n_m", f"[[{c['tvms_fraction'] * K0[0]:.4e}], [{c['tvms_fraction'] * K0[1]:.4e}]]")
    z = c["damping_ratio"] / 0.05
    t = setkey(t, "mesh", "damping_n_s_m", f"[{C0[0] * z:.4e}, {C0[1] * z:.4e}]")
    b = c["half_backlash_m"]
    t = setkey(t, "mesh", "half_backlash_m", f"[{b:.4e}, {1.2 * b:.4e}]")
    t = setkey(t, "load", "input_torque_n_m", repr(c["input_torque_n_m"]))
    t = setkey(t, "load", "output_torque_n_m", repr(4.0 * c["input_torque_n_m"]))
    t = setkey(t, "sfd", "clearance_m", f"{c['clearance_m']:.4e}")
    if screening:
        t = setkey(t, "study", "lyapunov_settle_periods", "200")
        t = setkey(t, "study", "lyapunov_periods", "200")
        t = setkey(t, "study", "lyapunov_max_periods", "200")
    return t

def run(args):
    t = time.time()
    p = subprocess.run(args, capture_output=True, text=True)
    return p, time.time() - t

def score(report, damper):
    s = next(d for d in report["dampers"] if d["damper"] == damper)
    pts = lambda rs: sum(round((r["hi_rpm"] - r["lo_rpm"]) / report["speeds_rpm"][2]) + 1 for r in rs)
    chaotic = pts(s["chaotic_ranges"])
    events = sum(1 for e in s["bifurcation_events"] if e["bifurcation"] in ("neimark_sacker", "period_doubling"))
    nonperiodic = pts([r for r in s["class_ranges"] if r["class"] != "periodic"])
    bistable = pts(s["bistable_ranges"])
    return {"chaotic_points": chaotic, "ns_pd_events": events, "nonperiodic_points": nonperiodic, "bistable_points": bistable}

rng = random.Random(20261215)
results, cpu = [], 0.0
for i in range(n_candidates):
    c = candidate(rng)
    cfg = out / f"candidate-{i:02d}.toml"
    cfg.write_text(config(c, True))
    p, dt = run([gearsfd, "sweep", "--config", str(cfg), "--damper", "none", "--directions", "forward",
                 "--rpm", "8000:16400:933.3333333333334", "--out", str(out / f"screen-{i:02d}.mcap"), "--force",
                 "--quiet", "--json", "--threads", "1"])
    cpu += dt
    row = {"candidate": i, **{k: round(v, 9) for k, v in c.items()}, "seconds": round(dt, 1)}
    if p.returncode not in (0, 3):
        row["rejected"] = p.stderr.strip().splitlines()[-1] if p.stderr.strip() else f"exit {p.returncode}"
    else:
        row.update(score(json.loads(p.stdout), "none"))
    print(json.dumps(row), flush=True)
    results.append(row)

ok = [r for r in results if "rejected" not in r]
ok.sort(key=lambda r: (r["chaotic_points"], r["ns_pd_events"], r["nonperiodic_points"]), reverse=True)
full = []
for r in ok[:n_full]:
    i = r["candidate"]
    cfg = out / f"full-{i:02d}.toml"
    cfg.write_text(config({k: r[k] for k in candidate(random.Random(0))}, False))
    p, dt = run([gearsfd, "study", "--config", str(cfg), "--out", str(out / f"full-{i:02d}.mcap"), "--force", "--quiet", "--json"])
    cpu += 2 * dt
    if p.returncode not in (0, 3):
        full.append({"candidate": i, "rejected": p.stderr.strip()})
        continue
    rep = json.loads(p.stdout)
    full.append({"candidate": i, "wall_s": round(dt, 1), "none": score(rep, "none"), "sfd": score(rep, "sfd")})
    print(json.dumps(full[-1]), flush=True)
print(json.dumps({"screened": len(results), "rejected": len(results) - len(ok), "full_studies": full, "cpu_s_approx": round(cpu)}))
