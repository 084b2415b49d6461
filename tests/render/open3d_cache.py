#!/usr/bin/python3
"""A fluid sequence's point cache, read by Open3D (a client users load them
in), agrees with the file and with the physics.

  open3d_cache.py PBLS SCENES_DIR WORK_DIR

Simulates frames 0 to 3 of scenes/splash.json (t = 0.1 s at 30 fps), then
reads frame 3's cache with Open3D's tensor reader, which keeps every vertex
property, and checks:
  - the point count is the header's, the particles first ("comment
    pbls_particles N"), and x y z value vx vy vz equal, bit for bit, a
    little-endian float32 parse of the same bytes (Open3D reads what we
    wrote, in the order we wrote it);
  - every particle is inside the domain [0, 0.4]^3 and inside its own
    fluid: level-set value below h / 2 = 0.005 m (not below 0: the smoothed
    indicator rounds the pool's top corners, where the corner particles
    measured +0.0009 m);
  - the drop is still in free fall at t = 0.1 s (its lowest point, 0.24 -
    0.05 - g t^2 / 2 = 0.141 m, is above the pool's top at 0.08 m), so the
    particles above y = 0.12 move with vy = -g t = -0.981 m/s: within 2%
    (the solver's pressure acts inside the drop too, but a drop at rest
    relative to itself needs none; 2% bounds the weak compression the drop
    starts with);
  - the density (property `density`, state the solver continues from,
    sequence.h) is rho0 = 1000 within 1% on every particle (the weakly
    compressible solver's design bound: c0 >= 10 times the largest speed,
    docs/fluids.md sec. 2) and 0 on every surface point;
  - the pool is at rest: the particles below y = 0.1 have an RMS speed
    below 0.05 m/s. A pool released at rho0 settles to its hydrostatic
    compression with an acoustic velocity of about g H / c0 = 9.81 * 0.08
    / 24 = 0.03 m/s at the start, damped since; the eruption this guards
    against (a restore that drops the density) measured metres a second.
Exit 77 (ctest's skip) when Open3D is not installed (Debian's
python3-open3d, which .ci/quickstart installs: 69 packages, 71 MB), and
a failure instead when CI is set, as for a missing CGAL mesh
(tests/test_skip.h).
"""
import os
import subprocess
import sys

try:
    import numpy as np
    import open3d as o3d
except ImportError as e:
    if os.environ.get("CI", "") not in ("", "0", "false"):
        print(f"FAILED: CI is set and Open3D is not installed ({e}); apt-get install python3-open3d")
        sys.exit(1)
    print(f"skipped: Open3D is not installed ({e}); apt-get install python3-open3d")
    sys.exit(77)

pbls, scenes, work = sys.argv[1:4]
os.makedirs(work, exist_ok=True)
subprocess.run([pbls, "render", os.path.join(scenes, "splash.json"), "--simulate-only", "--frames", "0-3",
                "--out", work, "--no-claim", "--force", "--quiet"], check=True)
path = os.path.join(work, "splash.0003.ply")
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)


data = open(path, "rb").read()
end = data.index(b"end_header\n") + len(b"end_header\n")
header = data[:end].decode("ascii").splitlines()
count = int(next(l for l in header if l.startswith("element vertex")).split()[2])
props = [l.split()[2] for l in header if l.startswith("property")]
particles = int(next(l for l in header if l.startswith("comment pbls_particles")).split()[2])
check(props == ["x", "y", "z", "value", "vx", "vy", "vz", "density"], f"properties {props}")
raw = np.frombuffer(data[end:end + 4 * len(props) * count], dtype="<f4").reshape(count, len(props))

cloud = o3d.t.io.read_point_cloud(path)
pos = cloud.point["positions"].numpy()
check(pos.shape == (count, 3), f"Open3D read {pos.shape[0]} points, the header says {count}")
check(np.array_equal(pos, raw[:, :3]), "Open3D's positions differ from the file's floats")
for k, name in enumerate(["value", "vx", "vy", "vz", "density"]):
    col = cloud.point[name].numpy().reshape(-1)
    check(np.array_equal(col, raw[:, 3 + k]), f"Open3D's '{name}' differs from the file's floats")

p = raw[:particles]
check(0 < particles < count, f"{particles} particles of {count} points")
check(bool(np.all((p[:, :3] >= 0.0) & (p[:, :3] <= 0.4))), "a particle lies outside the domain [0, 0.4]^3")
check(bool(np.all(p[:, 3] < 0.005)), f"{int(np.sum(p[:, 3] >= 0.005))} particles have a level-set value >= h / 2")
check(float(np.median(p[:, 3])) < -0.01, f"median particle value {np.median(p[:, 3])} is not well inside")
drop = p[p[:, 1] > 0.12]
expected = -9.81 * 0.1
check(len(drop) > 100, f"only {len(drop)} particles above y = 0.12")
if len(drop):
    worst = float(np.max(np.abs(drop[:, 5] / expected - 1.0)))
    print(f"{len(drop)} drop particles, vy mean {drop[:, 5].mean():.5f} m/s vs {expected:.5f}, worst relative {worst:.4f}")
    check(worst < 0.02, f"drop vy off free fall by {worst:.4f} (bound 0.02)")
rho = p[:, 7]
drho = float(np.max(np.abs(rho / 1000.0 - 1.0)))
print(f"particle density {rho.min():.3f} to {rho.max():.3f} kg/m^3, largest |rho / rho0 - 1| {drho:.5f}")
check(drho < 0.01, f"a particle's density is off rho0 by {drho:.5f} (bound 0.01)")
check(bool(np.all(raw[particles:, 7] == 0.0)), "a surface point has a nonzero density")
pool = p[p[:, 1] < 0.1]
check(len(pool) > 1000, f"only {len(pool)} pool particles below y = 0.1")
if len(pool):
    rms = float(np.sqrt(np.mean(np.sum(pool[:, 4:7] ** 2, axis=1))))
    print(f"{len(pool)} pool particles, RMS speed {rms:.5f} m/s")
    check(rms < 0.05, f"the pool moves: RMS speed {rms:.5f} m/s (bound 0.05)")
print(f"Open3D {o3d.__version__}: {count} points, {particles} particles, {len(failures)} failures")
sys.exit(1 if failures else 0)
