# Martin and Moyce's (1952) dam break in Blender's Mantaflow (a grid
# liquid solver with particles: incompressible, a pressure projection each
# step), independent of pbls, on the same problem as `pbls bench
# fluid-dam-break` (docs/fluids.md sec. 5, "Dam break"), which runs it with
# --blender.
#
#   blender -b --factory-startup --python tests/fluids/blender_dam_break.py -- \
#       --cells 10 [--cells 20 ...] [--method APIC|FLIP] [--depth 0.5] \
#       [--fps 100] [--out FILE]
#   blender ... -- --free-fall --cells 10      (the clock check, below)
#
# The method: APIC (affine particle-in-cell) by default. Mantaflow's FLIP
# (flip ratio 0.97, Blender's default) was tried first and is not usable
# here: from T ~ 2 a film one or two cells thick runs along the floor at up
# to 4 m/s, above the 2 sqrt(2 g a) = 2.1 m/s no dam break can reach, the
# liquid's volume (cells holding particles) grows by 17%, and the front
# hits the far wall (Z = 6) by T = 2.3 to 2.7; worse at 20 cells per a and
# with smaller steps, the same at 4 times the depth and at a = 1 m
# (docs/fluids.md sec. 5). APIC's transfer does not add that energy.
#
# Blender is a user of this project, not a dependency: CI does not install
# it, and nothing in the build needs it.
#
# The setup (lengths in metres, Blender's z up, the tank along x):
#   - a = 0.05715 m; the column [0, a] x [0, depth] x [0, 2a] against the
#     left wall of a tank [0, 6a] x [0, depth] x [0, 3a] (depth 0.5 a by
#     default, as the pbls 3D run);
#   - gravity 9.81 m/s^2 (the scene's default, -z), no viscosity (Mantaflow's
#     liquid has none unless its separate viscosity solver is switched on; the
#     pbls run uses water's 1e-6 m^2/s, whose boundary layer is under 1 mm
#     here, docs/fluids.md);
#   - walls: Mantaflow's domain border as obstacle cells on all six sides.
#     Its wall condition sets the normal velocity component on obstacle
#     faces to zero and leaves the tangential one, i.e. free-slip walls
#     (pbls's walls are free-slip as well).
#   - The border obstacle takes up the outermost cell layer of the grid, so
#     the Blender domain is padded by that layer on every side: its fluid
#     cells are exactly [0, 6a] x [0, depth] x [0, 3a]. Frame 1's particle
#     bounds and count check this (printed, and in the JSON).
#   - resolution: `cells` per a, the domain's longest side 6 * cells + 2
#     cells long (the padding).
#   - time: `fps` frames per second of simulated time (default 100: 10 ms
#     frames), Mantaflow's adaptive sub-steps with a CFL of 1 cell within
#     each frame; the front at the experiment's T = t sqrt(2g/a) is
#     interpolated linearly between the two frames around t (the front's
#     acceleration, at most about g, makes that error g dt^2 / 8 = 0.002 a).
#   - The clock: Mantaflow's adaptive step ends every frame 10^-4 of its own
#     time unit late (its guard against round-off; Blender sets that unit
#     to 1/2.5 s, DT_DEFAULT 0.1 per frame at 25 fps), so frame f shows
#     t = (f - 1) (1/fps + 4e-5 s), not (f - 1) / fps: 0.4% later at 100
#     fps, 4% at 1000 fps. The times here include it. The free fall shows
#     it: in its first frame a block fell 8.2% farther than the g dt^2 of a
#     semi-implicit Euler step at 1000 fps (1.04^2 = 1.082), 0.8% at 100.
#
# The front: Z = (x_front + dx/4) / a, where x_front is the largest x of the
# liquid's particles (APIC or FLIP), dx/4 being half the particles' initial spacing (2 per cell
# per axis), the same convention as pbls's "max x + h/2". Also reported: the
# connected front (the last particle, walking from the wall in x, before a
# gap wider than 2 dx) and the floor front (the same over the particles
# within 2 dx of the floor), as pbls reports them.
#
# `--free-fall`: a block of liquid released in the middle of the domain;
# its lowest and highest particles and the particles' mean height against
# g t^2 / 2 until it lands, a check that Mantaflow's units are seconds and
# metres as set here (Blender converts gravity from m/s^2 with the scene's
# frame rate). It is what showed the clock's overshoot (above).
import argparse
import json
import math
import os
import shutil
import sys
import tempfile
import time

import bpy

A = 0.05715
G = 9.81
# Martin and Moyce (1952), the (T, Z) pairs the issue quotes
# (pbls/fluids/fluid_validation.cpp martin_moyce_data).
DATA = [(0.41, 1.11), (0.84, 1.22), (1.19, 1.44), (1.43, 1.67), (1.63, 1.89), (1.83, 2.11), (1.98, 2.33),
        (2.20, 2.56), (2.32, 2.78), (2.51, 3.00), (2.65, 3.22), (2.83, 3.44), (2.98, 3.67), (3.11, 3.89),
        (3.33, 4.11)]
MANTA_FRAME_EXTRA = 1e-4 / 2.5  # s per frame: Mantaflow's 1e-4 overshoot, in seconds (header)
PAD = 1  # obstacle layers Mantaflow puts on the domain border (checked at frame 1)


def parse():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="blender_dam_break.py")
    p.add_argument("--cells", type=int, action="append", help="cells per a (repeatable; default 10)")
    p.add_argument("--depth", type=float, default=0.5, help="tank depth in units of a")
    p.add_argument("--fps", type=int, default=100, help="frames per simulated second")
    p.add_argument("--cfl", type=float, default=1.0, help="Mantaflow's CFL number (cells per sub-step)")
    p.add_argument("--substeps-max", type=int, default=32, help="Mantaflow's largest sub-step count per frame")
    p.add_argument("--method", choices=["APIC", "FLIP"], default="APIC",
                   help="Mantaflow's particle-grid transfer (APIC: see the header)")
    p.add_argument("--free-fall", action="store_true", help="the time-unit check instead of the dam break")
    p.add_argument("--out", help="write the JSON here (default: stdout)")
    p.add_argument("--check", action="store_true",
                   help="check the runs (volume, Z at t = 0, no runaway front) and exit 1 if one fails (ctest)")
    p.add_argument("--keep-cache", help="keep Mantaflow's cache in this directory")
    a = p.parse_args(argv)
    a.cells = a.cells or [10]
    for c in a.cells:
        if c < 4 or c % 2:
            p.error(f"--cells {c}: need an even number >= 4 (the depth is cells/2 cells)")
    if a.depth <= 0.0:
        p.error("--depth must be positive")
    return a


def box(name, lo, hi):
    """A mesh cube spanning [lo, hi] (world coordinates)."""
    bpy.ops.mesh.primitive_cube_add(size=2.0)
    o = bpy.context.object
    o.name = name
    o.location = [(l + h) / 2 for l, h in zip(lo, hi)]
    o.scale = [(h - l) / 2 for l, h in zip(lo, hi)]
    bpy.ops.object.transform_apply(location=False, rotation=False, scale=True)
    return o


def build(cells, depth, fps, cfl, substeps_max, cache, free_fall, method="APIC"):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    sc.render.fps = fps
    sc.render.fps_base = 1.0
    sc.unit_settings.scale_length = 1.0
    sc.gravity = (0.0, 0.0, -G)
    sc.use_gravity = True
    dx = A / cells
    L = [6.0 * A, depth * A, 3.0 * A]
    dom = box("Domain", [-PAD * dx] * 3, [l + PAD * dx for l in L])
    m = dom.modifiers.new("Fluid", 'FLUID')
    m.fluid_type = 'DOMAIN'
    ds = m.domain_settings
    ds.domain_type = 'LIQUID'
    ds.simulation_method = method
    ds.use_fractions = False  # (True takes 9% of the column's cells at frame 1 at 10 cells per a)
    ds.resolution_max = 6 * cells + 2 * PAD
    for side in ("front", "back", "left", "right", "top", "bottom"):
        setattr(ds, "use_collision_border_" + side, True)
    # The liquid's particles (FLIP or APIC alike) become a particle system
    # we can read. Its RNA
    # update (which adds that system) runs only on a change, and the flag may
    # already be set: clear it first.
    ds.use_flip_particles = False
    ds.use_flip_particles = True
    # Particles in the whole liquid, not only in Mantaflow's
    # default narrow band of 3 cells under the surface, so that the particle
    # count measures the volume. The front is read from the surface
    # particles either way.
    ds.particle_band_width = 1000.0
    ds.use_viscosity = False
    ds.surface_tension = 0.0
    ds.use_adaptive_timesteps = True
    ds.cfl_condition = cfl
    ds.timesteps_min = 1
    ds.timesteps_max = substeps_max
    ds.time_scale = 1.0
    ds.cache_type = 'REPLAY'
    ds.cache_directory = cache
    ds.cache_frame_start = 1
    ds.cache_frame_end = sc.frame_end = 100000
    sc.frame_start = 1
    if free_fall:
        lo, hi = [2.5 * A, 0.0, 1.8 * A], [3.5 * A, depth * A, 2.8 * A]
    else:
        lo, hi = [0.0, 0.0, 0.0], [A, depth * A, 2.0 * A]
    # The flow box reaches a cell into the walls so that every fluid cell of
    # the column is inside it; the wall cells themselves hold no liquid.
    flo = box("Column", [l - (PAD * dx if l == 0.0 else 0.0) for l in lo], hi)
    fm = flo.modifiers.new("Fluid", 'FLUID')
    fm.fluid_type = 'FLOW'
    fs = fm.flow_settings
    fs.flow_type = 'LIQUID'
    fs.flow_behavior = 'GEOMETRY'  # liquid once, at the first frame
    fs.flow_source = 'MESH'
    fs.use_initial_velocity = False
    flo.hide_render = True
    return dom, dx, lo, hi


def particles(dom):
    """World positions of the FLIP particles at the current frame."""
    ev = dom.evaluated_get(bpy.context.evaluated_depsgraph_get())
    out = []
    for ps in ev.particle_systems:
        for q in ps.particles:
            out.append(tuple(q.location))
    return out


def connected(xs, gap):
    """The last x before a gap wider than `gap`, walking up from the wall."""
    if not xs:
        return 0.0
    xs = sorted(xs)
    k = 0
    while k + 1 < len(xs) and xs[k + 1] - xs[k] <= gap:
        k += 1
    return xs[k]


def fronts(pts, dx):
    xs = [p[0] for p in pts]
    floor = [p[0] for p in pts if p[2] < 2.0 * dx]
    half = 0.25 * dx
    return ((max(xs) + half) / A, (connected(xs, 2.0 * dx) + half) / A, (connected(floor, 2.0 * dx) + half) / A)


def bounds(pts):
    return [[min(p[i] for p in pts) for i in range(3)], [max(p[i] for p in pts) for i in range(3)]]


def run(cells, args):
    cache = args.keep_cache or tempfile.mkdtemp(prefix="pbls_manta_")
    if args.keep_cache:
        cache = os.path.join(cache, f"cells{cells}{'_fall' if args.free_fall else ''}")
        shutil.rmtree(cache, ignore_errors=True)
    dom, dx, lo, hi = build(cells, args.depth, args.fps, args.cfl, args.substeps_max, cache, args.free_fall,
                            args.method)
    sc = bpy.context.scene
    frame_dt = 1.0 / args.fps + MANTA_FRAME_EXTRA
    # Frame f shows the state at t = (f - 1) frame_dt: frame 1 is the
    # initial liquid, each later frame one frame of simulation on.
    t0 = time.time()
    sc.frame_set(1)
    p0 = particles(dom)
    if not p0:
        raise SystemExit("blender_dam_break.py: no liquid particles at frame 1 (is this Blender built with Mantaflow?)")
    b0 = bounds(p0)
    vol_cells = len(p0) / 8.0  # 2 particles per cell per axis
    res = {"cells_per_a": cells, "method": args.method, "dx": dx, "fps": args.fps, "cfl": args.cfl, "depth_over_a": args.depth,
           "grid": [6 * cells + 2 * PAD, round(args.depth * cells) + 2 * PAD, 3 * cells + 2 * PAD],
           "frame1_particles": len(p0), "frame1_bounds": b0,
           "frame1_volume": vol_cells * dx ** 3,
           "column_volume": (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2])}
    print(f"[manta] cells {cells}: grid {res['grid']}, {len(p0)} particles, "
          f"bounds {b0}, volume {res['frame1_volume']:.4e} vs {res['column_volume']:.4e}", flush=True)
    if args.free_fall:
        z0 = b0[0][2]
        res["frame1_z_max"] = b0[1][2]
        zc0 = sum(p[2] for p in p0) / len(p0)
        rows = []
        f = 1
        while True:
            f += 1
            sc.frame_set(f)
            t = (f - 1) * frame_dt
            exact = z0 - 0.5 * G * t * t
            if exact < 0.3 * A:
                break
            pts = particles(dom)
            zmin = bounds(pts)[0][2]
            zc = sum(p[2] for p in pts) / len(pts)
            rows.append({"t": t, "z_max": bounds(pts)[1][2], "z_min": zmin, "z_exact": exact, "z_mean": zc, "n": len(pts)})
        res["free_fall"] = rows
        for r in rows:
            r["z_mean_exact"] = zc0 - 0.5 * G * r["t"] ** 2
        res["max_abs_err_over_dx"] = max(abs(r["z_min"] - r["z_exact"]) for r in rows) / dx
        res["seconds"] = time.time() - t0
        return res
    scale = math.sqrt(A / (2.0 * G))  # t = T sqrt(a / 2g)
    frames = [(0.0,) + fronts(p0, dx)]
    f = 1
    t_end = DATA[-1][0] * scale
    while frames[-1][0] < t_end:
        f += 1
        sc.frame_set(f)
        frames.append(((f - 1) * frame_dt,) + fronts(particles(dom), dx))
        if f % 20 == 0:
            print(f"[manta] cells {cells}: frame {f}, t = {frames[-1][0]:.4f} s, Z = {frames[-1][1]:.3f}",
                  f"({time.time() - t0:.0f} s)", flush=True)

    def at(t, k):
        for i in range(1, len(frames)):
            if frames[i][0] >= t:
                (ta, *za), (tb, *zb) = frames[i - 1], frames[i]
                w = (t - ta) / (tb - ta)
                return za[k] * (1.0 - w) + zb[k] * w
        raise ValueError(t)

    res["T"] = [T for T, _ in DATA]
    res["Z_experiment"] = [Z for _, Z in DATA]
    for k, key in enumerate(("Z", "Z_connected", "Z_floor")):
        zs = [at(T * scale, k) for T, _ in DATA]
        res[key] = zs
        res["max_rel_diff" + key[1:]] = max(abs(z - ze) / ze for z, (_, ze) in zip(zs, DATA))
    res["Z_at_t0"] = frames[0][1]
    res["frames"] = len(frames)
    # Every frame's (t, Z), for the front speed between the T values.
    res["frame_t"] = [round(fr[0], 6) for fr in frames]
    res["frame_Z"] = [round(fr[1], 4) for fr in frames]
    res["seconds"] = time.time() - t0
    if not args.keep_cache:
        shutil.rmtree(cache, ignore_errors=True)
    return res


def main():
    args = parse()
    out = {"benchmark": "blender-mantaflow-dam-break", "blender": bpy.app.version_string, "a": A,
           "front": "max x of the liquid's particles + dx/4 (half their initial spacing); frames interpolated linearly",
           "walls": "Mantaflow domain border obstacles (free-slip)", "viscosity": 0.0, "runs": []}
    for c in args.cells:
        out["runs"].append(run(c, args))
    text = json.dumps(out, indent=2)
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(text + "\n")
    print("[manta] JSON" if args.out else "", flush=True)
    print(text, flush=True)
    if args.check and not args.free_fall:
        bad = [m for r in out["runs"] for m in check(r)]
        for m in bad:
            print("[manta] CHECK FAILED:", m, flush=True)
        if bad:
            sys.exit(1)
        print("[manta] checks passed", flush=True)


def check(r):
    """The script's own correctness on one run (the ctest in
    tests/fluids/CMakeLists.txt), with the reason for each bound."""
    bad = []
    n = r["cells_per_a"]
    # Frame 1 holds the column: the particle count times dx^3 / 8 is its
    # volume. Jitter and the seeding leave it within 0.1% (10 to 28 cells);
    # a lost or doubled layer of cells is 1/n = 10% at 10 cells.
    v = r["frame1_volume"] / r["column_volume"]
    if abs(v - 1.0) > 0.01:
        bad.append(f"{n} cells: frame 1 holds {v:.4f} of the column's volume (bound 1%)")
    # The front at t = 0 is the column's face: Z = 1 within the particles'
    # jitter (0.1 of a quarter cell) plus round-off; the dx/4 offset alone
    # is 0.025 at 10 cells.
    if abs(r["Z_at_t0"] - 1.0) > 0.01:
        bad.append(f"{n} cells: Z(0) = {r['Z_at_t0']:.4f}, not 1 within 0.01")
    # No runaway: between frames the front moves at most at Ritter's
    # shallow-water front speed 2 sqrt(g 2a), i.e. dZ/dT = 2, which no
    # release from rest can beat; and it has not reached the far wall
    # (Z = 6) by T = 3.33.
    t, z = r["frame_t"], r["frame_Z"]
    scale = math.sqrt(A / (2.0 * G))
    speed = max((z[i] - z[i - 1]) / ((t[i] - t[i - 1]) / scale) for i in range(1, len(t)))
    if speed > 2.0:
        bad.append(f"{n} cells: the front moved at dZ/dT = {speed:.2f} between frames, above Ritter's 2")
    if r["Z"][-1] > 5.9:
        bad.append(f"{n} cells: the front is at the far wall by T = 3.33 (Z = {r['Z'][-1]:.2f})")
    if any(not math.isfinite(x) for x in r["Z"] + r["Z_floor"] + r["Z_connected"]):
        bad.append(f"{n} cells: a non-finite front")
    return bad


main()
