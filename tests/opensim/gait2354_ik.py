"""OpenSim's own inverse kinematics of the Gait2354 walk, for linkfit's comparison.

Usage: python3 gait2354_ik.py PIPELINE_DIR WORK_DIR OUT_JSON

Runs OpenSim's InverseKinematicsTool with the pipeline's own setup (subject01_Setup_IK.xml, the
scaled model OutputReference/subject01_simbody.osim, subject01_walk1.trc, 0.4-1.6 s) in WORK_DIR,
with its marker locations reported, and writes OUT_JSON: the seconds tool.run() took, the
frames solved, and per marker the RMS (m) over the frames of the distance between the measured
marker and OpenSim's model marker.
"""
import json, math, os, shutil, sys, time

import opensim as osim

src, work, out = sys.argv[1], sys.argv[2], sys.argv[3]
os.makedirs(work, exist_ok=True)
for f in ["subject01_Setup_IK.xml", "subject01_walk1.trc"]:
    shutil.copy(os.path.join(src, f), work)
shutil.copy(os.path.join(src, "OutputReference", "subject01_simbody.osim"), work)
os.chdir(work)
osim.Logger.setLevelString("off")
tool = osim.InverseKinematicsTool("subject01_Setup_IK.xml")
tool.set_report_marker_locations(True)
tool.setResultsDir("results")
tool.setOutputMotionFileName("ik.mot")
t0 = time.perf_counter()
tool.run()
seconds = time.perf_counter() - t0


def table(path):
    lines = open(path).read().splitlines()
    i = [k for k, l in enumerate(lines) if l.strip().lower() == "endheader"][0]
    head = lines[i + 1].split("\t")
    rows = [[float(x) for x in l.split()] for l in lines[i + 2:] if l.strip()]
    return [h.strip() for h in head], rows


head, model = table(os.path.join("results", "subject01_ik_model_marker_locations.sto"))
measured = osim.TimeSeriesTableVec3("subject01_walk1.trc")
labels = list(measured.getColumnLabels())
times = list(measured.getIndependentColumn())
rms = {}
for name in labels:
    if name + "_tx" not in head:
        continue
    c = head.index(name + "_tx")
    col = measured.getDependentColumn(name)
    s, k = 0.0, 0
    for row in model:
        t = row[0]
        i = min(range(len(times)), key=lambda j: abs(times[j] - t))
        m = col[i]
        p = [m.get(0) / 1000.0, m.get(1) / 1000.0, m.get(2) / 1000.0]
        if any(math.isnan(v) for v in p):
            continue
        s += sum((p[a] - row[c + a]) ** 2 for a in range(3))
        k += 1
    if k:
        rms[name] = math.sqrt(s / k)
json.dump({"seconds": seconds, "frames": len(model), "marker_rms_m": rms}, open(out, "w"), indent=1)
