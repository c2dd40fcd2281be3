#!/usr/bin/env python3
"""Regression checks of the thermosph program (run by ctest, label `regression`).

1. A malformed scene exits 2 with file:line and key, and creates no output folder.
2. A run that goes unstable exits 3, names step/time/particle, keeps its last good
   output and leaves no *.tmp file.
3. bar_wall at resolution 0.5 (1200 particles) to 10 us reproduces the stored
   observables in tests/data/bar_wall_r05_10us.json (regenerate with
   tests/data/regenerate.sh after an intended change) and conserves energy.
"""
import csv
import json
import os
import subprocess
import sys
import tempfile

exe, cases, data = sys.argv[1], sys.argv[2], sys.argv[3]
failures = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def run(args):
    return subprocess.run([exe] + args, capture_output=True, text=True)


with tempfile.TemporaryDirectory() as tmp:
    # 1. bad input
    bad = os.path.join(tmp, "bad.toml")
    with open(os.path.join(cases, "bar_wall_ul.toml")) as f:
        text = f.read()
    with open(bad, "w") as f:
        f.write(text.replace("poisson_ratio = 0.33", "poisson_ratio = 0.55"))
    out = os.path.join(tmp, "bad_out")
    r = run(["run", bad, "--out", out])
    check(r.returncode == 2, "non-physical nu exits 2 (got %d)" % r.returncode)
    line = next(i + 1 for i, l in enumerate(text.splitlines()) if l.startswith("poisson_ratio"))
    check(("bad.toml:%d" % line) in r.stderr and "poisson_ratio" in r.stderr and "0.5" in r.stderr,
          "message names file:line, key and range: " + r.stderr.strip())
    check(not os.path.exists(out), "no output folder for a bad scene")
    r = run(["run", os.path.join(cases, "bar_wall_ul.toml"), "--out", out, "--set", "sph.kernal=gaussian"])
    check(r.returncode == 2 and "sph.kernal" in r.stderr and "unknown key" in r.stderr, "unknown --set key exits 2")

    # 2. instability: a density-collapse bound no impact can satisfy
    out = os.path.join(tmp, "unstable")
    r = run(["run", os.path.join(cases, "bar_wall_ul.toml"), "--out", out, "-q",
             "--set", "mechanics.max_density_ratio=1.002", "--set", "output.interval=0.2e-6"])
    check(r.returncode == 3, "instability exits 3 (got %d)" % r.returncode)
    check("step" in r.stderr and "t = " in r.stderr and "particle id" in r.stderr, "names step, time, particle: " + r.stderr.strip()[:200])
    files = os.listdir(out)
    check(not any(f.endswith(".tmp") for f in files), "no half-written files")
    check("particles.pvd" in files and any(f.endswith(".vtu") for f in files), "last good output kept")
    s = json.load(open(os.path.join(out, "summary.json")))
    check(s["status"] == "unstable", "summary says unstable")

    # dt below the floor: also exit 3, naming the particle that limits the step
    r = run(["run", os.path.join(cases, "bar_wall_ul.toml"), "--out", os.path.join(tmp, "floor"), "-q",
             "--set", "mechanics.dt_floor=1.0"])
    check(r.returncode == 3 and "fell below the floor" in r.stderr and "limited by particle id" in r.stderr,
          "dt floor exits 3 and names the limiting particle: " + r.stderr.strip()[:160])

    # energy balance past its limit: exit 3 with the drift, the step and the fastest particle
    out = os.path.join(tmp, "drift")
    r = run(["run", os.path.join(cases, "bar_wall_ul.toml"), "--out", out, "-q",
             "--set", "mechanics.max_energy_drift=1e-9", "--set", "output.interval=0.2e-6"])
    check(r.returncode == 3 and "energy balance drifted" in r.stderr and "particle id" in r.stderr,
          "energy drift exits 3 and names the particle: " + r.stderr.strip()[:200])
    rows = list(csv.DictReader(open(os.path.join(out, "energy.csv"))))
    check(len(rows) >= 2 and abs(float(rows[-1]["relative_drift"])) > 1e-9, "energy.csv ends with the drifted row")
    check(not any(f.endswith(".tmp") for f in os.listdir(out)), "no half-written files after the drift stop")

    # the elastic impact case: the switch keeps the viscous loss under 1% of the impact
    # energy (measured 0.46%); the wall force lasts about 2L/c = 9.34 us (measured 10.9 us)
    out = os.path.join(tmp, "elastic")
    r = run(["run", os.path.join(cases, "bar_wall_elastic_ul.toml"), "--out", out, "-q", "--set", "output.vtk=false"])
    check(r.returncode == 0, "bar_wall_elastic runs")
    s = json.load(open(os.path.join(out, "summary.json")))
    e = s["energy_J_per_m"]
    check(e["viscous_fraction_of_initial"] < 0.01, "elastic impact loses < 1%% to viscosity (%.4f)" % e["viscous_fraction_of_initial"])
    check(s["max_abs_energy_drift"] < 0.01, "elastic impact energy balance within 1%%: %.4f" % s["max_abs_energy_drift"])
    d = s["wall_contact"]["duration_s"]
    check(d is not None and 0.9 * 9.344e-6 < d < 1.25 * 9.344e-6, "contact lasts about 2L/c: %s" % d)
    rows = list(csv.DictReader(open(os.path.join(out, "energy.csv"))))
    check(abs(float(rows[-1]["viscous_fraction"]) - e["viscous_fraction_of_initial"]) < 1e-9,
          "energy.csv's viscous_fraction matches summary.json")

    # 3. small bar_wall against the stored observables
    out = os.path.join(tmp, "bw")
    r = run(["run", os.path.join(cases, "bar_wall_ul.toml"), "--out", out, "-q",
             "--set", "sph.resolution=0.5", "--set", "scene.end_time=10e-6", "--set", "output.vtk=false"])
    check(r.returncode == 0, "bar_wall r=0.5 runs")
    s = json.load(open(os.path.join(out, "summary.json")))
    ref = json.load(open(os.path.join(data, "bar_wall_r05_10us.json")))
    b, rb = s["bodies"][0], ref["bodies"][0]
    # Same code, same inputs: results agree to ~1e-12 across thread counts; the
    # tolerances (0.2% of the shortening, 1% of eps_p) allow compiler/CPU changes
    # (FMA contraction) but catch any change of physics.
    shortening, ref_shortening = 25e-3 - b["final_length_m"], 25e-3 - rb["final_length_m"]
    check(abs(shortening - ref_shortening) < 2e-3 * ref_shortening + 1e-7,
          "shortening %.6e m vs reference %.6e m" % (shortening, ref_shortening))
    check(abs(b["max_effective_plastic_strain"] - rb["max_effective_plastic_strain"]) < 1e-2 * rb["max_effective_plastic_strain"],
          "max eps_p %.5f vs reference %.5f" % (b["max_effective_plastic_strain"], rb["max_effective_plastic_strain"]))
    check(s["max_abs_energy_drift"] < 5e-3, "energy drift %.2e < 0.5%%" % s["max_abs_energy_drift"])
    check(b["impact_face_width_m"] > 7.5e-3, "impact face widened (mushrooming): %.4e m" % b["impact_face_width_m"])

    # 4. reproducible for a fixed thread count
    out2 = os.path.join(tmp, "bw2")
    run(["run", os.path.join(cases, "bar_wall_ul.toml"), "--out", out2, "-q", "--set", "sph.resolution=0.5",
         "--set", "scene.end_time=10e-6", "--set", "output.vtk=false"])
    e1 = open(os.path.join(out, "energy.csv")).read()
    e2 = open(os.path.join(out2, "energy.csv")).read()
    check(e1 == e2, "two runs with the same thread count give identical energy.csv")

    # a rerun into the same folder with fewer snapshots leaves no stale ones
    out3 = os.path.join(tmp, "rerun")
    run(["run", os.path.join(cases, "bar_wall_ul.toml"), "--out", out3, "-q", "--set", "sph.resolution=0.5",
         "--set", "scene.end_time=4e-6"])
    run(["run", os.path.join(cases, "bar_wall_ul.toml"), "--out", out3, "-q", "--set", "sph.resolution=0.5",
         "--set", "scene.end_time=2e-6"])
    vtus = sorted(f for f in os.listdir(out3) if f.endswith(".vtu"))
    pvd = open(os.path.join(out3, "particles.pvd")).read()
    check(all(v in pvd for v in vtus) and len(vtus) == pvd.count("<DataSet"),
          "rerun: %d snapshots, all in the .pvd" % len(vtus))

    # 5. thermal-only scene: runs without mechanics, CVODE statistics in the summary,
    # heat content only falls (cold edge + convection to a colder ambient), far past
    # the explicit stability limit
    out = os.path.join(tmp, "hp")
    r = run(["run", os.path.join(cases, "heat_plate.toml"), "--out", out, "-q", "--set", "sph.resolution=0.4",
             "--set", "output.interval=50"])
    check(r.returncode == 0, "heat_plate (1600 particles) runs: " + r.stderr.strip()[:200])
    s = json.load(open(os.path.join(out, "summary.json")))
    check(s["solver"]["steps"] > 0 and s["solver"]["linear_iterations"] > 0 and "PCG" in s["solver"]["name"]
          and s["solver"]["choice"].startswith("auto: 1600 unknowns"),
          "summary carries the CVODE statistics and the automatic solver choice")
    check(s["end_time_over_explicit_limit"] > 1000, "end time %.0f x the explicit limit" % s["end_time_over_explicit_limit"])
    # forward Euler would need end_time_over_explicit_limit steps; BDF needs far fewer
    # (134 measured at this coarse resolution, ratio 1139): a factor 5 margin.
    check(s["solver"]["steps"] < 0.2 * s["end_time_over_explicit_limit"],
          "CVODE steps %d vs %.0f explicit steps" % (s["solver"]["steps"], s["end_time_over_explicit_limit"]))
    check(s["heat_content_J_per_m"]["final"] < s["heat_content_J_per_m"]["initial"], "the plate loses heat")
    check(300.0 < s["temperature_K"]["max"] < 800.0, "the hot spot spread (max %.1f K)" % s["temperature_K"]["max"])
    check(os.path.exists(os.path.join(out, "particles.pvd")), "thermal VTK series written")
    # thermal-only in (r, z) and the same file revolved into 3D: the rings' and the 3D
    # cylinder's heat content and core temperature agree (measured: +0.38% and -0.76 K at
    # 1 600 rings vs 12 640 particles; the exact core temperature is tested in
    # tests/verification/test_axisymmetric.cpp)
    quench = {}
    for label, extra in (("axisymmetric", []), ("3d", ["--set", "scene.geometry=3d", "--set", "sph.resolution=0.5"])):
        out = os.path.join(tmp, "quench_" + label)
        r = run(["run", os.path.join(cases, "quench_cylinder.toml"), "--out", out, "-q"] + extra)
        check(r.returncode == 0, "quench_cylinder (%s) runs: %s" % (label, r.stderr.strip()[:200]))
        s = json.load(open(os.path.join(out, "summary.json")))
        rows = list(csv.DictReader(open(os.path.join(out, "history.csv"))))
        quench[label] = (s, rows[-1])
        check(s["geometry"] == label and "heat_content_J" in s and os.path.exists(os.path.join(out, "particles.pvd")),
              "quench_cylinder (%s): geometry, heat content in J, VTK series" % label)
        if label == "axisymmetric":  # the rings' masses in the snapshots, as a mechanics scene writes them
            first = open(os.path.join(out, "particles_00000.vtu"), "rb").read()
            check(b'Name="ring_mass"' in first, "quench_cylinder (r, z): ring_mass in the VTK snapshots")
    (sa, ha), (s3, h3) = quench["axisymmetric"], quench["3d"]
    heat = s3["heat_content_J"]["final"] / sa["heat_content_J"]["final"] - 1.0
    core = float(h3["core_temperature"]) - float(ha["core_temperature"])
    check(abs(heat) < 0.02 and abs(core) < 3.0,
          "quench_cylinder: 3D vs axisymmetric heat content %+.2f%%, core %+.2f K" % (100 * heat, core))

    # thermal keys in a mechanics scene are refused
    bad = os.path.join(tmp, "bad2.toml")
    with open(bad, "w") as f:
        f.write(text + "\n[[thermal_bc]]\nkind = \"fixed\"\ntemperature = 300.0\n")
    r = run(["run", bad, "--out", os.path.join(tmp, "bad2"), "-q"])
    check(r.returncode == 2 and "thermal_bc" in r.stderr, "thermal keys in a mechanics scene exit 2: " + r.stderr.strip()[:160])

    # 6. coupled scenes: a parameter the physics does not use is refused, naming it
    bad = os.path.join(tmp, "bad3.toml")
    with open(bad, "w") as f:
        f.write(text.replace('eos = "linear"', 'eos = "linear"\ntaylor_quinney = 0.9'))
    r = run(["run", bad, "--out", os.path.join(tmp, "bad3"), "-q"])
    check(r.returncode == 2 and "taylor_quinney" in r.stderr and "thermomechanical" in r.stderr,
          "taylor_quinney in a mechanics scene exits 2: " + r.stderr.strip()[:160])
    # a short coupled run: exit 0, temperatures and the heat ledger in the outputs.
    # A fine cooling output interval must not send the clock back (a review found it).
    out = os.path.join(tmp, "coupled")
    r = run(["run", os.path.join(cases, "impact_then_cooling.toml"), "--out", out, "-q",
             "--set", "sph.resolution=0.5", "--set", "phase.1.end_time=0.05", "--set", "phase.1.output_interval=1e-3"])
    check(r.returncode == 0, "impact_then_cooling (short) exits 0 (got %d): %s" % (r.returncode, r.stderr[-300:]))
    if r.returncode == 0:
        s = json.load(open(os.path.join(out, "summary.json")))
        th = s["thermal"]
        check(th["max_temperature_K"] > 450.0, "the impact heats the face (max T %.1f K)" % th["max_temperature_K"])
        check(th["surface_heat_J_per_m"] < 0.0, "convection removes heat during cooling")
        check([p["mechanics"] for p in s["phases"]] == [True, False], "impact phase then cooling phase")
        check(abs(s["energy_J_per_m"]["relative_drift"]) < 0.005,
              "energy ledger closed across the switch (frozen kinetic %.1f J/m booked; drift %.2e)"
              % (s["energy_J_per_m"]["frozen_kinetic"], s["energy_J_per_m"]["relative_drift"]))
        with open(os.path.join(out, "history.csv")) as f:
            head = f.readline()
            times = [float(line.split(",")[0]) for line in f]
        check("max_temperature" in head and "centre_temperature" in head, "history.csv has temperatures")
        check(all(b > a for a, b in zip(times, times[1:])), "history times strictly increase across the phases")
        pvd = open(os.path.join(out, "particles.pvd")).read()
        switch = s["phases"][0]["end_s"]
        check(("timestep=\"%.12g\"" % switch) in pvd, "a snapshot at the phase switch (t = %.6g s)" % switch)
        # Independent of the ledger's own bookkeeping: the heat that left (enthalpy
        # change of the integrated ODE) equals the integral of the surface power
        # sum A h (T_inf - T) over the recorded rows (trapezoid; 3%: rows are 10 per
        # decade in the cooling phase).
        rows = list(csv.DictReader(open(os.path.join(out, "energy.csv"))))
        integral = sum(0.5 * (float(a["surface_power"]) + float(b["surface_power"])) * (float(b["time"]) - float(a["time"]))
                       for a, b in zip(rows, rows[1:]))
        lost = float(rows[-1]["surface_heat"])
        check(abs(integral - lost) < 0.03 * abs(lost),
              "surface heat %.4g J/m = integral of the surface power %.4g J/m" % (lost, integral))
    # conduction off cannot cool; a c(T) that vanishes below the melting point is refused
    r = run(["run", os.path.join(cases, "impact_then_cooling.toml"), "--out", os.path.join(tmp, "off"), "-q",
             "--set", "coupling.conduction=\"off\""])
    check(r.returncode == 2 and "cooling phase" in r.stderr, "conduction off with a cooling phase exits 2: " + r.stderr.strip()[:160])
    r = run(["run", os.path.join(cases, "bar_wall_thermal_ul.toml"), "--out", os.path.join(tmp, "slope"), "-q",
             "--set", "material.0.specific_heat_slope=-0.004"])
    check(r.returncode == 2 and "specific_heat_slope" in r.stderr, "c(T) vanishing below the solidus exits 2: " + r.stderr.strip()[:160])

    # 7. hostile input (issue 7's audit): every case exits 2, names the key, makes no folder
    hostile = [
        (["scene.end_time=2e-6", "output.history_interval=1e-30"], "output.history_interval"),
        (["output.interval=1e-30"], "output.interval"),
        (["scene.end_time=5e-324", "output.interval=0"], "scene.end_time"),
        (["wall.0.normal=[inf,0]"], "wall.0.normal"),
        (["wall.0.point=[-inf,0]"], "wall.0.point"),
        (["body.0.velocity=[nan,0]"], "body.0.velocity"),
        (["body.0.velocity=[-1e300,0]"], "body.0.velocity"),
        (["body.0.min=[nan,0]"], "body.0.min"),
        (["body.0.size=[inf,1]"], "body.0.size"),
        (["body.0.size=[1e-300,1e-300]"], "body.0.size"),
        (["probe.0.position=[nan,0]"], "probe.0.position"),
        (["body.0.cells=[46341,46341]"], "body.cells"),
        (["body.0.cells=[100000,100000]"], "body.cells"),
        (["scene.name=bad\udcff\udcfename"], "scene.name"),
        (["probe.0.name=a,b"], "probe.0.name"),
    ]
    for sets, key in hostile:
        out = os.path.join(tmp, "hostile")
        args = ["run", os.path.join(cases, "bar_wall_ul.toml"), "--out", out, "-q"]
        for x in sets:
            args += ["--set", x]
        try:
            r = subprocess.run([exe] + args, capture_output=True, text=True, timeout=20, errors="replace")
            ok = r.returncode == 2 and key in r.stderr and not os.path.exists(out)
            check(ok, "--set %s exits 2 naming %s, no folder (got %d: %s)" % (" ".join(sets), key, r.returncode, r.stderr.strip()[:120]))
        except subprocess.TimeoutExpired:
            check(False, "--set %s returns (it hung)" % " ".join(sets))
    more = [("bar_wall_ul.toml", ["material.0.youngs_modulus=1e300"], "youngs_modulus"),
            ("heat_plate.toml", ["body.0.velocity=[1,0]"], "velocity"),
            ("heat_plate.toml", ["mechanics.cfl=0.2"], "mechanics"),
            ("heat_plate.toml", ["material.0.conductivity_slope=-0.005"], "conductivity_slope"),
            ("bar_wall_ul.toml", ["material.0.reference_temperature=500"], "reference_temperature")]
    for case, sets, key in more:
        out = os.path.join(tmp, "hostile2")
        args = ["run", os.path.join(cases, case), "--out", out, "-q"]
        for x in sets:
            args += ["--set", x]
        r = run(args)
        check(r.returncode == 2 and key in r.stderr and not os.path.exists(out),
              "%s --set %s exits 2 naming %s (got %d)" % (case, " ".join(sets), key, r.returncode))
    r = run(["run", "/dev/zero", "--out", os.path.join(tmp, "zero")])
    check(r.returncode == 2 and "regular file" in r.stderr, "/dev/zero as a scene exits 2")
    with open(os.path.join(tmp, "rerun", "history.csv")) as f:
        rows = f.read().splitlines()
    check(len(rows) > 2 and rows[-1].split(",")[0] != rows[-2].split(",")[0], "the last history row is written once")
    r = run(["run", os.path.join(cases, "bar_wall_ul.toml"), "--out", os.path.join(tmp, "thr"), "--threads", "100000"])
    check(r.returncode == 2 and "--threads" in r.stderr, "--threads 100000 exits 2 with a message")
    # a rerun with output.vtk = false leaves no old series or index behind, nor an old summary
    out = os.path.join(tmp, "rerun")
    run(["run", os.path.join(cases, "bar_wall_ul.toml"), "--out", out, "-q", "--set", "scene.end_time=1e-6"])
    r = run(["run", os.path.join(cases, "bar_wall_ul.toml"), "--out", out, "--set", "scene.end_time=1e-6",
             "--set", "output.vtk=false"])
    files = os.listdir(out)
    check(not any(f.startswith("particles") for f in files) and "ParaView" not in r.stdout,
          "a rerun without VTK output leaves no old .vtu/.pvd and names none: " + " ".join(sorted(files)))

    # exit codes of their own: 5 stopped at max_steps, 4 the heat solver gave up
    r = run(["run", os.path.join(cases, "bar_wall_ul.toml"), "--out", os.path.join(tmp, "maxs"), "-q",
             "--set", "scene.max_steps=10"])
    check(r.returncode == 5 and "max_steps" in r.stderr, "max_steps reached exits 5 (got %d)" % r.returncode)
    r = run(["run", os.path.join(cases, "heat_plate.toml"), "--out", os.path.join(tmp, "cv"), "-q",
             "--set", "thermal.max_steps=2"])
    check(r.returncode == 4 and "thermal.max_steps" in r.stderr,
          "CVODE giving up exits 4 and says which setting (got %d: %s)" % (r.returncode, r.stderr.strip()[:160]))

    # SIGINT / SIGTERM: stop at the next step, keep everything, say so, exit 128 + signal
    import signal
    import time
    for sig, code in ((signal.SIGINT, 130), (signal.SIGTERM, 143)):
        out = os.path.join(tmp, "sig%d" % code)
        # 2 ms of simulated time: far longer than the 1.5 s wait on any machine (the
        # shipped 35 us takes about 1.3 s here since cfl 0.6, and the signal must land mid-run).
        p = subprocess.Popen([exe, "run", os.path.join(cases, "bar_wall_ul.toml"), "--out", out, "-q",
                              "--set", "scene.end_time=2e-3"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(1.5)
        p.send_signal(sig)
        _, err = p.communicate(timeout=60)
        files = os.listdir(out) if os.path.isdir(out) else []
        ok = p.returncode == code and "interrupted" in err and not any(f.endswith(".tmp") for f in files)
        if ok:
            s = json.load(open(os.path.join(out, "summary.json")))
            pvd = open(os.path.join(out, "particles.pvd")).read()
            ok = s["status"] == "interrupted" and all(f in pvd for f in files if f.endswith(".vtu"))
        check(ok, "signal %d: exit %d (got %s), status interrupted, no temporaries, the .pvd complete" % (sig, code, p.returncode))

    # checkpoint / restart: a run stopped early (max_steps, a signal) writes
    # checkpoint.bin; --restart continues it, and the continued run matches the
    # uninterrupted one bit for bit (same thread count): tables, index, snapshots.
    # The (r, z) Taylor bar with its revolved ParaView view: that series too.
    taylor_3d = ["scene.geometry=3d", "sph.resolution=0.2", "coupling.conduction=\"on\""]
    taylor_revolved_view = ["sph.resolution=0.25", "output.revolved_copies=6"]
    # (case, settings, the step it stops at before the restart)
    short_elastic = ["sph.resolution=0.5", "body.0.size=[6.25e-3, 7.5e-3]", "body.0.cells=[30, 40]"]
    for case, extra, stop in (("bar_wall_ul.toml", [], 30),
                              ("bar_wall_thermal_ul.toml", ["sph.resolution=0.5", "coupling.conduction=\"on\""], 30),
                              ("taylor_42crmo4_thermal.toml", taylor_3d, 30),
                              ("taylor_copper.toml", taylor_revolved_view, 30),
                              ("two_bars_tl.toml", ["sph.resolution=0.5"], 30),
                              ("bar_wall_tl.toml", ["sph.resolution=0.5", "wall.0.kind=\"kinematic\""], 30),
                              ("bar_wall_thermal.toml", ["sph.resolution=0.5", "coupling.interval=1e-6"], 30),
                              # squeezed hard enough (700 m/s) that particles pressed towards the
                              # symmetry plane hold conduction images of their own at step 30
                              ("two_bars_thermal.toml", ["sph.resolution=0.5", "coupling.conduction=\"on\"",
                                                         "coupling.interval=0.25e-6", "body.0.velocity=[700.0, 0.0]"],
                               30),
                              # a short elastic bar (6.25 mm, 300 particles) whose rigid ghost wall lets
                              # it go at about 2.4 us (step ~56): stopped before the release (step 30, the
                              # restart runs across it) and after it (step 70, the released state restored)
                              ("bar_wall_elastic.toml", short_elastic, 30),
                              ("bar_wall_elastic.toml", short_elastic, 70)):
        base = ["scene.end_time=4e-6", "output.interval=1e-6"] + extra
        def sets(lst):
            out = []
            for x in lst:
                out += ["--set", x]
            return out
        ref, cont = os.path.join(tmp, "ref_%d_%s" % (stop, case)), os.path.join(tmp, "cont_%d_%s" % (stop, case))
        run(["run", os.path.join(cases, case), "--out", ref, "-q"] + sets(base))
        r1 = run(["run", os.path.join(cases, case), "--out", cont, "-q"] + sets(base + ["scene.max_steps=%d" % stop]))
        has_ckpt = os.path.exists(os.path.join(cont, "checkpoint.bin"))
        r2 = run(["run", os.path.join(cases, case), "--out", cont, "-q", "--restart"] + sets(base))
        compared = ["history.csv", "energy.csv", "particles.pvd", "particles_00004.vtu"]
        if extra is taylor_revolved_view:
            compared += ["particles_revolved.pvd", "particles_revolved_00004.vtu"]
        same = all(os.path.exists(os.path.join(ref, f)) and
                   open(os.path.join(ref, f), "rb").read() == open(os.path.join(cont, f), "rb").read()
                   for f in compared)
        check(r1.returncode == 5 and has_ckpt and r2.returncode == 0 and same,
              "%s stopped at step %d and restarted matches the uninterrupted run bit for bit (exit %d, %d)"
              % (case, stop, r1.returncode, r2.returncode))
        if case == "bar_wall_elastic.toml":  # the rigid ghost wall: the window holds the release (before it, or restored after it)
            s = json.load(open(os.path.join(ref, "summary.json")))
            m = s.get("mirror_contact") or {}
            check(m.get("engaged_at_end") == 0 and m.get("last_release_s") is not None
                  and 1.5e-6 < m["last_release_s"] < 3.5e-6,
                  "%s: the wall let the short bar go at %s s (stop at step %d)" % (case, m.get("last_release_s"), stop))
        r3 = run(["run", os.path.join(cases, case), "--out", cont, "-q", "--restart"]
                 + sets(base + ["material.0.density=2800"]))
        check(r3.returncode == 2 and "another scene" in r3.stderr, "a checkpoint of another scene is refused")
        if extra is taylor_3d:
            # The axisymmetric scene revolved into 3D through the program: whole-body units,
            # a round face, x/y/z probe columns, the staircase volume reported, and the
            # artificial stress its "auto" turns on in 3D (off in (r, z)).
            s = json.load(open(os.path.join(ref, "summary.json")))
            b = s["bodies"][0]
            header = open(os.path.join(ref, "history.csv")).readline()
            check(s["geometry"] == "3d" and s["artificial_stress_epsilon"] == 0.3
                  and "energy_J" in s and "thermal_energy_J" in s["thermal"]
                  and "face_centre_z" in header and abs(b["volume_ratio"] - 1.0) < 0.05
                  and abs(b["impact_face_widths_m"][0] - b["impact_face_widths_m"][1]) < 1e-9
                  and b["impact_face_diameter_m"] > 6.4e-3 and s["max_abs_energy_drift"] < 5e-3
                  # where the peak plastic strain is: on the impact face row (x, y, z)
                  and len(b["max_effective_plastic_strain_position_m"]) == 3
                  and b["max_effective_plastic_strain_position_m"][1] < 1e-3,
                  "the thermal Taylor bar revolved into 3D (%d particles): summary, history columns, face %.3f mm"
                  % (s["particles"], 1e3 * b["impact_face_diameter_m"]))
    # inside a cooling phase: interval checkpoints restart CVODE in the running run too,
    # so a restart from the last one (at 0.04 s of 0.05 s) reproduces the tail exactly
    import shutil
    base = ["sph.resolution=0.5", "phase.1.end_time=0.05", "phase.1.output_interval=0.01",
            "output.checkpoint_interval=0.02"]
    ia, ib = os.path.join(tmp, "cool_a"), os.path.join(tmp, "cool_b")
    sets = []
    for x in base:
        sets += ["--set", x]
    ra = run(["run", os.path.join(cases, "impact_then_cooling.toml"), "--out", ia, "-q"] + sets)
    shutil.copytree(ia, ib)
    rb = run(["run", os.path.join(cases, "impact_then_cooling.toml"), "--out", ib, "-q", "--restart"] + sets)
    vtus = sorted(f for f in os.listdir(ia) if f.endswith(".vtu"))
    same = all(open(os.path.join(ia, f), "rb").read() == open(os.path.join(ib, f), "rb").read()
               for f in ["history.csv", "energy.csv", "particles.pvd"] + vtus)
    check(ra.returncode == 0 and rb.returncode == 0 and same,
          "a restart inside the cooling phase reproduces its tail bit for bit (%d snapshots)" % len(vtus))
    # thermal scenes: a restart from the last interval checkpoint reproduces the tail
    ta, tb = os.path.join(tmp, "heat_a"), os.path.join(tmp, "heat_b")
    ra = run(["run", os.path.join(cases, "heat_plate.toml"), "--out", ta, "-q", "--set", "output.checkpoint_interval=50"])
    shutil.copytree(ta, tb)
    rb = run(["run", os.path.join(cases, "heat_plate.toml"), "--out", tb, "-q", "--restart",
              "--set", "output.checkpoint_interval=50"])
    files = sorted(f for f in os.listdir(ta) if f.endswith((".vtu", ".csv", ".pvd")))
    same = all(open(os.path.join(ta, f), "rb").read() == open(os.path.join(tb, f), "rb").read() for f in files)
    check(ra.returncode == 0 and rb.returncode == 0 and same,
          "a thermal restart from its checkpoint reproduces the run bit for bit (%d files)" % len(files))
    # a checkpoint of another program version is refused with a clear message
    ver = subprocess.run([exe, "--version"], capture_output=True, text=True).stdout.split()[-1].encode()
    path = os.path.join(tb, "checkpoint.bin")
    data = open(path, "rb").read()
    open(path, "wb").write(data.replace(ver, b"9" * len(ver), 1))
    r = run(["run", os.path.join(cases, "heat_plate.toml"), "--out", tb, "-q", "--restart",
             "--set", "output.checkpoint_interval=50"])
    check(r.returncode == 2 and "written by thermosph 9" in r.stderr, "a checkpoint of another version is refused: "
          + r.stderr.strip()[:140])
    r = run(["run", os.path.join(cases, "bar_wall_ul.toml"), "--out", os.path.join(tmp, "nockpt"), "-q", "--restart"])
    check(r.returncode == 2 and "checkpoint" in r.stderr, "--restart without a checkpoint exits 2")
    check(os.path.exists(os.path.join(tmp, "sig130", "checkpoint.bin")), "SIGINT wrote a checkpoint")

    # 8. a full disk (a 1.5 MB tmpfs, if this machine lets root mount one): the failing
    # file and the reason are named, no temporary stays, every snapshot kept is complete
    # and listed, summary.json says why.
    small = os.path.join(tmp, "small")
    os.makedirs(small)
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=1500k", "tmpfs", small], capture_output=True).returncode == 0:
        try:
            out = os.path.join(small, "r")
            r = run(["run", os.path.join(cases, "bar_wall_ul.toml"), "--out", out, "-q",
                     "--set", "output.interval=1e-6", "--set", "scene.end_time=20e-6"])
            files = os.listdir(out)
            # the reason as VTK names it: its OutOfDiskSpaceError, or the system's ENOSPC
            # text when it reports errno (appended-data mode does)
            full = ("OutOfDiskSpace", "No space left on device")
            check(r.returncode == 1 and any(w in r.stderr for w in full), "full disk exits 1 naming the reason: " + r.stderr.strip()[:160])
            check(not any(f.endswith(".tmp") for f in files), "no temporary left on a full disk: " + " ".join(sorted(files)))
            vtus = sorted(f for f in files if f.endswith(".vtu"))
            pvd = open(os.path.join(out, "particles.pvd")).read()
            check(all(v in pvd for v in vtus) and all(open(os.path.join(out, v), "rb").read().rstrip().endswith(b"</VTKFile>") for v in vtus),
                  "every kept snapshot is complete and in the .pvd (%d)" % len(vtus))
            summary = json.load(open(os.path.join(out, "summary.json")))
            check(summary["status"] == "failed" and any(w in summary.get("message", "") for w in full), "summary.json says why")
        finally:
            subprocess.run(["umount", small])
    else:
        print("skip full-disk check: cannot mount a tmpfs here")

print("%d failure(s)" % len(failures))
sys.exit(1 if failures else 0)
