#!/usr/bin/env python3
"""Band averages of the normal stress differences of sphere runs on each floor, from the fields
files of `lscd run --fields-out` (one per replica), with errors from the scatter between the
replicas (Student t, K - 1 degrees of freedom; the replicas are fillings with distinct seeds).

usage: band_stresses.py DIR   (a sweep directory, runs named <anything>-<floor>-s<seed>, each with
fields.json; or a directory of <run>.fields.json[.gz] files, as recordings/floor/fields/)

Band cells: shear_band = 1 and phi >= 0.3, as `lscd report`. "Above 2 d": band cells whose
centre is at least 2 d_p above the floor (z = 0). Outside: bulk cells (phi >= 0.3) not in the
band and at least 2 d from the side walls. N1 = sxx - syy, N2 = syy - szz, N3 = szz - sxx.
"""
import gzip, json, math, os, re, sys
from statistics import mean, stdev

D = 8.55e-3
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571}


def cells(f, name):
    for c in f["cell_fields"]:
        if c["name"] == name:
            return [math.nan if v is None else v for v in c["value"]]
    raise KeyError(name)


def scalar(f, name):
    for s in f["scalars"]:
        if s["name"] == name:
            return math.nan if s["value"] is None else s["value"]
    return math.nan


def run_values(path):
    f = json.load(gzip.open(path) if path.endswith(".gz") else open(path))
    ye, ze = f["grid"]["y_edges"], f["grid"]["z_edges"]
    ny, nz = len(ye) - 1, len(ze) - 1
    yc = [(ye[i] + ye[i + 1]) / 2 for i in range(ny)]
    zc = [(ze[k] + ze[k + 1]) / 2 for k in range(nz)]
    phi, band = cells(f, "packing_fraction"), cells(f, "shear_band")
    sxx, syy, szz = (cells(f, n) for n in ("stress_xx", "stress_yy", "stress_zz"))
    p = cells(f, "pressure")
    half_width = max(abs(ye[0]), abs(ye[-1]))
    sel = {"band": [], "band_above_2d": [], "outside": []}
    for k in range(nz):
        for i in range(ny):
            c = k * ny + i
            if not (phi[c] >= 0.3):
                continue
            if band[c] == 1:
                sel["band"].append(c)
                if zc[k] >= 2 * D:
                    sel["band_above_2d"].append(c)
            elif abs(yc[i]) <= half_width - 2 * D:
                sel["outside"].append(c)
    out = {}
    for where in ("band", "band_above_2d"):
        cs = sel[where]
        m = lambda v: mean(v[c] for c in cs)
        n1, n2, n3, pr = m([a - b for a, b in zip(sxx, syy)]), m([a - b for a, b in zip(syy, szz)]), m([a - b for a, b in zip(szz, sxx)]), m(p)
        out[where] = {"N1": n1, "N2": n2, "N3": n3, "P": pr, "N1/P": n1 / pr, "N2/P": n2 / pr, "N3/P": n3 / pr}
    out["phi_band_minus_outside"] = mean(phi[c] for c in sel["band"]) - mean(phi[c] for c in sel["outside"])
    out["depression_mm"] = 1e3 * scalar(f, "surface_depression_band")
    out["t"] = (f.get("first_sample_time"), f.get("last_sample_time"), f.get("complete_batches"))
    return out


def main():
    root = sys.argv[1]
    groups = {}
    for entry in sorted(os.listdir(root)):
        run = re.sub(r"\.fields\.json(\.gz)?$", "", entry)
        m = re.match(r".*-(square|jittered)-s(\d+)$", run)
        path = os.path.join(root, entry)
        if os.path.isdir(path):
            path = os.path.join(path, "fields.json")
        if m and os.path.exists(path):
            groups.setdefault(m.group(1), []).append((run, run_values(path)))
    for floor, runs in groups.items():
        k = len(runs)
        print(f"## floor = {floor}: {k} replicas ({', '.join(r for r, _ in runs)})")
        def show(label, vals, unit, scale=1.0):
            vals = [v * scale for v in vals]
            if k >= 2:
                se = stdev(vals) / math.sqrt(k)
                print(f"  {label:<28} {mean(vals):+9.3f} ± {se:.3f} {unit}  (95 %: ± {T975[k - 1] * se:.3f}; replicas {', '.join(f'{v:+.3f}' for v in vals)})")
            else:
                print(f"  {label:<28} {vals[0]:+9.3f} {unit} (one replica)")
        for where in ("band", "band_above_2d"):
            for q in ("N1", "N2", "N3", "P"):
                show(f"{where} {q}", [r[where][q] for _, r in runs], "Pa")
            for q in ("N1/P", "N2/P", "N3/P"):
                show(f"{where} {q}", [r[where][q] for _, r in runs], "")
        show("phi band - outside", [r["phi_band_minus_outside"] for _, r in runs], "")
        show("surface depression", [r["depression_mm"] for _, r in runs], "mm")


if __name__ == "__main__":
    main()
