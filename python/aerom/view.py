"""aerom.view: the robot and its drifting base in 3D, from a plan folder written by `aerom plan`.

    import aerom.view
    scene = aerom.view.load_plan("out/case3-general")       # robot, trajectory, targets
    aerom.view.write_views("out/case3-general")              # snapshots.png/.svg, motion.mp4, view.html

From the command line, `python3 -m aerom.view DIR [DIR ...]` or scripts/view_case.py (main below).

Frames and units, as everywhere in aerom: the inertial frame I, the base frame B at the base CoM
(pose p_B, q_B from trajectory.csv, R = Rz(yaw) Ry(pitch) Rx(roll) for the rpy columns), link
frames as in the C++ model; metres and radians inside, degrees on screen. Each body's pose is
T_I,body(t) = T_I,B(t) T_B,body(q(t)), with T_B,body from the C++ kinematics
(`Robot.forward_kinematics`); the shapes are the robot's drawing (`Robot.visuals`: the URDF's
<visual> elements, stand-ins where a body has none). The interactive page evaluates the same
chain in JavaScript from the same numbers (the joints' placements and axes, the Bezier control
points and the CVODE base-pose samples), and its tests check it against trajectory.csv.

What the views show:
  snapshots  the robot at `instants` times (default 8) from t = 0 to T, overlaid with opacity
             rising with time; the base frame triad at each; the end-effector path (inertial);
             the target pose where the case has one; equal axis scales.
  motion     a video (mp4 through ffmpeg, else a GIF through Pillow) at real time, or sped up so it
             lasts at most `max_video_s`; time, speed-up and base roll/pitch/yaw on screen.
  view.html  one offline file (three.js r111 from Debian's libjs-three inlined; no network
             request): orbit camera, play/pause, a time slider, the base attitude and position
             curves with a cursor at the shown time, the target drawn, links coloured from the URDF.
"""
import csv
import json
import math
import os
import shutil
import sys
import tempfile
import time

import numpy as np

from . import _core

DEG = 180.0 / math.pi
THREE_DIR = os.environ.get("AEROM_THREE_DIR", "/usr/share/javascript/three")
TEMPLATE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "view_template.html")


class ViewError(ValueError):
    """A plan folder or robot that cannot be drawn; the message names the file and the reason."""


# ---------------------------------------------------------------------------------------------
# Geometry: each shape as a triangle mesh in its own frame (one tessellation for every view).

def _lathe(profile, segments):
    """A surface of revolution about z from (rho, z) points: vertices (N, 3) and faces (M, 3)."""
    verts, faces = [], []
    angles = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    for rho, z in profile:
        if rho == 0.0:
            verts.append([[0.0, 0.0, z]])
        else:
            verts.append(np.column_stack([rho * np.cos(angles), rho * np.sin(angles), np.full(segments, z)]))
    offsets = np.cumsum([0] + [len(v) for v in verts])
    for k in range(len(verts) - 1):
        a, b = offsets[k], offsets[k + 1]
        na, nb = len(verts[k]), len(verts[k + 1])
        for s in range(segments):
            s1 = (s + 1) % segments
            if na == 1 and nb == 1:
                continue
            if na == 1:
                faces.append([a, b + s, b + s1])
            elif nb == 1:
                faces.append([a + s, b, a + s1])
            else:
                faces.append([a + s, b + s, b + s1])
                faces.append([a + s, b + s1, a + s1])
    return np.vstack(verts), np.array(faces, dtype=np.int64)


def _box(size):
    hx, hy, hz = 0.5 * np.asarray(size, dtype=float)
    v = np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return v, f


def _hemisphere_profile(r, z0, sign, rings):
    # From the equator (rho = r at z0) to the pole (rho = 0 at z0 + sign r).
    a = np.linspace(0.0, 0.5 * np.pi, rings + 1)
    return [(r * math.cos(t) if k < rings else 0.0, z0 + sign * r * math.sin(t)) for k, t in enumerate(a)]


def _read_mesh(path, scale):
    # The C++ reader (collision.hpp readMeshTriangles, Assimp): what the distance checks hull, any
    # format Assimp reads (STL, OBJ, COLLADA with its unit and without its up-axis turn, as ROS).
    if not os.path.isfile(path):
        # A package:// URI is what the loader kept of a package it found in no ROS_PACKAGE_PATH folder.
        why = ("; its package is in no folder of ROS_PACKAGE_PATH: set it to the folder holding the package"
               if path.startswith("package://") else "")
        raise ViewError(f"{path}: mesh file not found (a mesh of the robot{why})")
    try:
        triangles = _core.mesh_triangles(path, [float(s) for s in scale])
    except ValueError as e:
        raise ViewError(f"{path}: not a readable mesh: {e}")
    verts = np.asarray(triangles, dtype=float).reshape(-1, 3)
    return verts, np.arange(len(verts), dtype=np.int64).reshape(-1, 3)


def shape_mesh(shape, segments=20):
    """Triangle mesh (vertices in the shape's frame, faces) of one `Robot.visuals` entry."""
    kind = shape["kind"]
    r, length = float(shape["radius"]), float(shape["length"])
    if kind == "box":
        return _box(shape["size"])
    if kind == "cylinder":
        h = 0.5 * length
        return _lathe([(0.0, -h), (r, -h), (r, h), (0.0, h)], segments)
    if kind == "sphere":
        prof = _hemisphere_profile(r, 0.0, -1, segments // 4)[::-1] + _hemisphere_profile(r, 0.0, 1, segments // 4)[1:]
        return _lathe(prof, segments)
    if kind == "capsule":
        h = 0.5 * length
        prof = _hemisphere_profile(r, -h, -1, segments // 4)[::-1] + _hemisphere_profile(r, h, 1, segments // 4)
        return _lathe(prof, segments)
    if kind == "mesh":
        return _read_mesh(shape["mesh"], shape["size"])
    raise ViewError(f"unknown shape kind '{kind}'")


# ---------------------------------------------------------------------------------------------
# The plan folder.

def _read_table(path):
    try:
        with open(path, newline="") as f:
            rows = [r for r in csv.reader(f) if r]
    except OSError as e:
        raise ViewError(f"{path}: cannot read: {e.strerror}")
    if len(rows) < 2:
        raise ViewError(f"{path}: no samples")
    header = rows[0]
    try:
        data = np.array([[float(x) for x in r] for r in rows[1:]])
    except ValueError as e:
        raise ViewError(f"{path}: not a table of numbers: {e}")
    if data.shape[1] != len(header) or not np.isfinite(data).all():
        raise ViewError(f"{path}: rows of the wrong length or non-finite values")
    return {h: data[:, k] for k, h in enumerate(header)}


def _read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except OSError as e:
        raise ViewError(f"{path}: cannot read: {e.strerror}")
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ViewError(f"{path}: not valid JSON: {e}")


def rotation_from_quaternion(w, x, y, z):
    """R of a unit quaternion (w, x, y, z), as aerom writes them (Hamilton, active)."""
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def rotation_from_rpy_deg(rpy_deg):
    r, p, y = np.asarray(rpy_deg, dtype=float) / DEG
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


def load_plan(directory, robot_file=None):
    """Everything the views draw, read from a plan folder: a dict (see write_views)."""
    import aerom  # the compiled kinematics; imported here so the geometry helpers need no build

    summary = _read_json(os.path.join(directory, "summary.json"))
    trajectory = _read_json(os.path.join(directory, "trajectory.json"))
    table = _read_table(os.path.join(directory, "trajectory.csv"))
    urdf = robot_file or summary.get("robot_file")
    if not urdf:
        raise ViewError(f"{os.path.join(directory, 'summary.json')}: robot_file: missing (a plan written before "
                        "aerom recorded it); pass the URDF with --robot")
    try:
        robot = aerom.Robot(urdf, end_effector=summary.get("end_effector_frame", ""),
                            lock_joints=summary.get("inputs", {}).get("lock_joints", []))
    except ValueError as e:
        raise ViewError(f"robot: {e}")
    n = robot.nq
    missing = [c for c in ["t", "px", "py", "pz", "qw", "qx", "qy", "qz", "roll", "pitch", "yaw",
                           "ee_px", "ee_py", "ee_pz"] + [f"q{i + 1}" for i in range(n)] if c not in table]
    if missing:
        raise ViewError(f"{os.path.join(directory, 'trajectory.csv')}: columns missing for a {n}-joint robot: "
                        + ", ".join(missing))
    q = np.column_stack([table[f"q{i + 1}"] for i in range(n)])
    inputs = summary.get("inputs", {})
    targets = []
    ee = summary.get("end_effector") or inputs.get("end_effector")
    if ee and ee.get("target") and ee.get("constrain", "pose") != "none":
        tgt = ee["target"]
        targets.append({"kind": "end_effector", "position_m": tgt["position_m"],
                        "rpy_deg": tgt.get("rpy_deg") if ee.get("constrain", "pose") == "pose" else None})
    base = inputs.get("base", {})
    if base.get("constrain_attitude") and base.get("desired"):
        targets.append({"kind": "base_attitude", "rpy_deg": base["desired"]["rpy_deg"],
                        "position_m": base["desired"]["position_m"] if base.get("constrain_position") else None})
    return {"directory": directory, "summary": summary, "trajectory": trajectory, "table": table,
            "robot": robot, "q": q, "targets": targets, "obstacles": obstacle_shapes(inputs),
            "name": summary.get("case", os.path.basename(os.path.normpath(directory)))}


def obstacle_shapes(inputs):
    """The case's obstacles (summary.json's inputs.obstacles) as shape dicts (as Robot.visuals, with
    the placement in the inertial frame)."""
    out = []
    for o in inputs.get("obstacles") or []:
        kind = next(k for k in ("box", "sphere", "cylinder") if k in o)
        g = o[kind]
        T = np.eye(4)
        T[:3, :3] = rotation_from_rpy_deg(g.get("rpy_deg", [0, 0, 0]))
        T[:3, 3] = g["position_m"]
        out.append({"kind": kind, "name": o["name"], "placement": T, "size": g.get("size_m", [0, 0, 0]),
                    "radius": g.get("radius_m", 0.0), "length": g.get("length_m", 0.0),
                    "rgba": [0.80, 0.20, 0.20, 0.35]})
    return out


def obstacle_triangles(scene, segments):
    """Every obstacle as triangles in the inertial frame: (triangles (m, 3, 3), colours (m, 4))."""
    tris, colours = [], []
    for o in scene["obstacles"]:
        v, f = shape_mesh(o, segments=segments)
        T = o["placement"]
        tris.append((v @ T[:3, :3].T + T[:3, 3])[f])
        colours.append(np.tile(o["rgba"], (len(f), 1)))
    if not tris:
        return np.zeros((0, 3, 3)), np.zeros((0, 4))
    return np.concatenate(tris), np.concatenate(colours)


def base_placements(scene):
    """T_I,B at every sample: (R (k, 3, 3), p (k, 3)); computed once per scene."""
    if "base_placements" not in scene:
        tb = scene["table"]
        R = np.array([rotation_from_quaternion(*w) for w in zip(tb["qw"], tb["qx"], tb["qy"], tb["qz"])])
        scene["base_placements"] = (R, np.column_stack([tb["px"], tb["py"], tb["pz"]]))
    return scene["base_placements"]


def world_shapes(scene, k, meshes):
    """Every shape's vertices in the inertial frame at sample k: list of (vertices, faces, rgba)."""
    R, p = base_placements(scene)
    bodies, _ = scene["robot"].forward_kinematics(scene["q"][k])
    out = []
    for shape, (v, f) in zip(scene["robot"].visuals, meshes):
        T = bodies[shape["body"]] @ shape["placement"]
        local = v @ T[:3, :3].T + T[:3, 3]
        out.append((local @ R[k].T + p[k], f, np.asarray(shape["rgba"], dtype=float)))
    return out


def world_triangles(scene, k, meshes, alpha=1.0, base_alpha=1.0):
    """All shapes at sample k as one triangle soup (triangles (m, 3, 3), colours (m, 4)): one
    collection, so that matplotlib depth-sorts every face against every other."""
    tris, colours = [], []
    for shape, (v, f, rgba) in zip(scene["robot"].visuals, world_shapes(scene, k, meshes)):
        c = rgba.copy()
        c[3] *= alpha * (base_alpha if shape["body"] == 0 else 1.0)
        tris.append(v[f])
        colours.append(np.tile(c, (len(f), 1)))
    return np.concatenate(tris), np.concatenate(colours)


def attitude_error_text(summary):
    if summary.get("inputs", {}).get("mode") == "fixed":
        return "base fixed"
    d = summary.get("base_final_to_desired")
    if d and "attitude_error_deg" in d:
        return f"final base attitude error {d['attitude_error_deg']:.3g} deg (to the target)"
    dist = summary.get("base_disturbance", {})
    if "final_attitude_deg" in dist:
        return f"final base attitude change {dist['final_attitude_deg']:.3g} deg (no attitude target)"
    return ""


def snapshot_samples(scene, instants):
    if not 2 <= instants <= 50:
        raise ViewError(f"instants: must be in [2, 50], got {instants}")
    t = scene["table"]["t"]
    wanted = np.linspace(t[0], t[-1], instants)
    return sorted({int(np.argmin(np.abs(t - w))) for w in wanted})


# ---------------------------------------------------------------------------------------------
# Matplotlib views.

def _scene_scale(points):
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, half = 0.5 * (lo + hi), 0.5 * float((hi - lo).max()) * 1.05
    return centre, max(half, 1e-6)


def _nice_step(x):
    """1, 2 or 5 times a power of ten, at most x."""
    power = 10.0 ** math.floor(math.log10(x))
    return max(m for m in (1.0, 2.0, 5.0) if m * power <= x) * power


def _equal_axes(ax, centre, half):
    for set_lim, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        set_lim(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")


def _triad(ax, R, p, length, alpha=1.0, gid=None, ls="-"):
    for k, c in enumerate(("tab:red", "tab:green", "tab:blue")):
        e = p + length * R[:, k]
        ax.plot([p[0], e[0]], [p[1], e[1]], [p[2], e[2]], color=c, lw=1.5, alpha=alpha, ls=ls, gid=gid, zorder=5)


def _draw_target(ax, target, scene, length):
    R_end, p_end = base_placements(scene)
    if target["kind"] == "end_effector":
        p = np.asarray(target["position_m"], dtype=float)
        ax.scatter(*p, marker="*", s=120, color="k", gid="target", label="end-effector target", zorder=8,
                   depthshade=False)
        if target["rpy_deg"] is not None:
            _triad(ax, rotation_from_rpy_deg(target["rpy_deg"]), p, length, ls="--", gid="target")
    else:
        p = np.asarray(target["position_m"], dtype=float) if target["position_m"] is not None else p_end[-1]
        _triad(ax, rotation_from_rpy_deg(target["rpy_deg"]), p, 1.6 * length, ls="--", gid="target")
        ax.plot([], [], color="k", ls="--", label="base target attitude")


def snapshot_figure(scene, instants=8):
    """The stroboscopic figure: (figure, the sample indices drawn)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    samples = snapshot_samples(scene, instants)
    meshes = [shape_mesh(s, segments=14) for s in scene["robot"].visuals]
    tb = scene["table"]
    ee = np.column_stack([tb["ee_px"], tb["ee_py"], tb["ee_pz"]])
    fig = plt.figure(figsize=(8, 7))
    # Robot below, lines and markers drawn over it (matplotlib cannot depth-sort lines against faces).
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
    ax.view_init(elev=14, azim=-60)
    points = [ee]
    R, p = base_placements(scene)
    for j, k in enumerate(samples):
        # Opacity rises with time; the base, which hardly moves, stays see-through so the arm shows.
        alpha = 0.15 + 0.85 * (j + 1) / len(samples)
        tris, colours = world_triangles(scene, k, meshes, alpha=alpha, base_alpha=0.45)
        ax.add_collection3d(Poly3DCollection(tris, facecolors=colours, edgecolors="none", gid=f"robot_{k}", zorder=1))
        points.append(tris.reshape(-1, 3))
    obstacle_tris, obstacle_colours = obstacle_triangles(scene, 20)
    if len(obstacle_tris):
        ax.add_collection3d(Poly3DCollection(obstacle_tris, facecolors=obstacle_colours, edgecolors="none",
                                             gid="obstacles", zorder=1))
        points.append(obstacle_tris.reshape(-1, 3))
        ax.plot([], [], color=(0.8, 0.2, 0.2), lw=6, alpha=0.35, label="obstacles")
    centre, half = _scene_scale(np.vstack(points))
    length = 0.25 * half
    for j, k in enumerate(samples):
        alpha = 0.15 + 0.85 * (j + 1) / len(samples)
        _triad(ax, R[k], p[k], length, alpha=alpha, gid="base_triad")
    ax.plot(ee[:, 0], ee[:, 1], ee[:, 2], color="k", lw=1.2, gid="ee_path", label="end-effector path", zorder=6)
    drawn = ee[samples]
    ax.scatter(drawn[:, 0], drawn[:, 1], drawn[:, 2], color="k", s=10, gid="ee_snapshots",
               label="end effector at the instants", zorder=7, depthshade=False)
    for target in scene["targets"]:
        _draw_target(ax, target, scene, length)
    ax.plot([], [], color="tab:red", label="base frame x, y, z (red, green, blue)")
    _equal_axes(ax, centre, half)
    T = tb["t"][-1]
    ax.set_title(f"{scene['name']}: the robot at {len(samples)} instants, t = 0 to {T:g} s (fainter = earlier)\n"
                 + attitude_error_text(scene["summary"]), fontsize=10)
    fig.legend(loc="lower center", ncol=2, fontsize=8, frameon=False)
    fig.subplots_adjust(left=0.0, right=1.0, bottom=0.1, top=0.92)
    return fig, samples


def write_snapshots(scene, directory, instants=8):
    import matplotlib.pyplot as plt
    fig, samples = snapshot_figure(scene, instants)
    for ext in ("png", "svg"):
        _atomic_write(os.path.join(directory, f"snapshots.{ext}"), lambda path: fig.savefig(path, dpi=120, format=ext))
    plt.close(fig)
    return samples


def write_video(scene, directory, fps=12, max_video_s=6.0):
    """motion.mp4 (ffmpeg) or motion.gif (Pillow): returns (path, speed-up)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    from matplotlib import animation
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    tb = scene["table"]
    t = tb["t"]
    T = float(t[-1] - t[0])
    speedup = max(1.0, T / max_video_s)
    frames = max(2, int(round(T / speedup * fps)) + 1)
    frame_times = np.linspace(t[0], t[-1], frames)
    samples = [int(np.argmin(np.abs(t - w))) for w in frame_times]
    meshes = [shape_mesh(s, segments=8) for s in scene["robot"].visuals]
    ee = np.column_stack([tb["ee_px"], tb["ee_py"], tb["ee_pz"]])
    everything = np.vstack([ee] + [v for k in (samples[0], samples[len(samples) // 2], samples[-1])
                                   for v, _, _ in world_shapes(scene, k, meshes)])
    centre, half = _scene_scale(everything)
    R, p = base_placements(scene)
    fig = plt.figure(figsize=(6.4, 5.6), dpi=100)
    ax = fig.add_subplot(projection="3d", computed_zorder=False)
    ax.view_init(elev=14, azim=-60)
    _equal_axes(ax, centre, half)
    # A grid of stated spacing instead of tick labels: the labels cost half of every frame.
    spacing = _nice_step(half / 2)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(matplotlib.ticker.MultipleLocator(spacing))
        axis.set_ticklabels([])
        axis.label.set_visible(False)
    ax.plot(ee[:, 0], ee[:, 1], ee[:, 2], color="0.5", lw=0.8)
    for target in scene["targets"]:
        _draw_target(ax, target, scene, 0.25 * half)
    obstacle_tris, obstacle_colours = obstacle_triangles(scene, 12)
    if len(obstacle_tris):
        ax.add_collection3d(Poly3DCollection(obstacle_tris, facecolors=obstacle_colours, edgecolors="none", zorder=1))
    robot = Poly3DCollection(np.zeros((0, 3, 3)), edgecolors="none", zorder=1)
    ax.add_collection3d(robot)
    triad = [ax.plot([], [], [], color=c, lw=1.5, zorder=5)[0] for c in ("tab:red", "tab:green", "tab:blue")]
    label = fig.text(0.02, 0.02, "", family="monospace", fontsize=9)
    fig.suptitle(f"{scene['name']} (inertial frame; grid {spacing:g} m)", fontsize=10)
    speed = "real time" if speedup == 1.0 else f"x{speedup:.3g} speed-up"

    def draw(k):
        tris, colours = world_triangles(scene, k, meshes, base_alpha=0.6)
        robot.set_verts(tris)
        robot.set_facecolor(colours)
        for c, line in enumerate(triad):
            e = p[k] + 0.25 * half * R[k][:, c]
            line.set_data_3d([p[k][0], e[0]], [p[k][1], e[1]], [p[k][2], e[2]])
        label.set_text(f"t = {t[k]:6.2f} s ({speed})   base roll {tb['roll'][k]:+7.3f}  pitch {tb['pitch'][k]:+7.3f}"
                       f"  yaw {tb['yaw'][k]:+7.3f} deg")

    if shutil.which("ffmpeg"):
        path, writer = os.path.join(directory, "motion.mp4"), animation.FFMpegWriter(
            fps=fps, codec="libx264", extra_args=["-preset", "veryfast", "-pix_fmt", "yuv420p", "-crf", "26"])
    else:
        path, writer = os.path.join(directory, "motion.gif"), animation.PillowWriter(fps=fps)

    def save(tmp):
        # One draw per frame (grab_frame renders it); FuncAnimation would draw each frame twice.
        with writer.saving(fig, tmp, dpi=100):
            for k in samples:
                draw(k)
                writer.grab_frame()
    _atomic_write(path, save)
    plt.close(fig)
    return path, speedup


# ---------------------------------------------------------------------------------------------
# The interactive page.

def page_data(scene):
    """What view.html embeds: the robot (joints, end-effector placement, shapes as triangle meshes),
    the plan (Bezier control points, T, the base-pose samples) and the targets. Every number that
    enters the page's kinematics is written with 17 significant digits (round-trip exact)."""
    robot = scene["robot"]
    traj = scene["trajectory"]
    tb = scene["table"]
    shapes = []
    for s in robot.visuals:
        v, f = shape_mesh(s, segments=24)
        shapes.append({"body": int(s["body"]), "kind": s["kind"], "link": s["link"], "stand_in": bool(s["stand_in"]),
                       "placement": np.asarray(s["placement"]).tolist(), "rgba": [float(c) for c in s["rgba"]],
                       "vertices": np.round(v, 6).ravel().tolist(), "faces": f.ravel().tolist()})
    cp = np.asarray(traj["control_points"], dtype=float)
    if cp.ndim != 2 or cp.shape[0] != robot.nq:
        raise ViewError(f"{os.path.join(scene['directory'], 'trajectory.json')}: control_points: expected {robot.nq} rows")
    return {
        "name": scene["name"],
        "T": float(traj["T"]),
        "control_points": cp.tolist(),
        "joints": [{"name": j["name"], "parent_to_joint": np.asarray(j["parent_to_joint"]).tolist(),
                    "axis": np.asarray(j["axis"]).tolist()} for j in robot.joints],
        "end_effector": np.asarray(robot.end_effector_placement).tolist(),
        "end_effector_frame": robot.end_effector_frame,
        "shapes": shapes,
        "samples": {k: tb[c].tolist() for k, c in [("t", "t"), ("px", "px"), ("py", "py"), ("pz", "pz"),
                                                   ("qw", "qw"), ("qx", "qx"), ("qy", "qy"), ("qz", "qz"),
                                                   ("roll", "roll"), ("pitch", "pitch"), ("yaw", "yaw"),
                                                   ("ee_px", "ee_px"), ("ee_py", "ee_py"), ("ee_pz", "ee_pz")]},
        "targets": [{"kind": t["kind"], "position_m": t["position_m"],
                     "R": rotation_from_rpy_deg(t["rpy_deg"]).tolist() if t["rpy_deg"] is not None else None}
                    for t in scene["targets"]],
        "obstacles": [{"name": o["name"], "placement": np.asarray(o["placement"]).tolist(), "rgba": o["rgba"],
                       "vertices": np.round(shape_mesh(o, segments=24)[0], 6).ravel().tolist(),
                       "faces": shape_mesh(o, segments=24)[1].ravel().tolist()} for o in scene["obstacles"]],
        "subtitle": attitude_error_text(scene["summary"]),
    }


def _script(path):
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except OSError as e:
        raise ViewError(f"{path}: cannot read ({e.strerror}); view.html inlines three.js from Debian's libjs-three "
                        "(scripts/setup.sh installs it)")


def page_html(scene):
    with open(TEMPLATE, encoding="utf-8") as f:
        html = f.read()
    three = _script(os.path.join(THREE_DIR, "three.min.js"))
    orbit = _script(os.path.join(THREE_DIR, "examples", "js", "controls", "OrbitControls.js"))
    data = json.dumps(page_data(scene), allow_nan=False, separators=(",", ":"))
    # Inside <script>, "</" would end the element: escape it in every inlined text.
    for text in (three, orbit, data):
        if "</script" in text.lower():
            raise ViewError("an inlined script contains '</script'")
    return (html.replace("/*AEROM_THREE*/", three).replace("/*AEROM_ORBIT*/", orbit)
            .replace("/*AEROM_DATA*/null", data))


def write_page(scene, directory):
    path = os.path.join(directory, "view.html")
    html = page_html(scene)
    def write(tmp):
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(html)
    _atomic_write(path, write)
    return path


def _atomic_write(path, write, suffix=""):
    """Write through a temporary file in the same folder, then rename: never a half-written view."""
    folder = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(prefix=".view-", suffix=suffix or os.path.splitext(path)[1], dir=folder)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp's 0600 would hide the views from other users
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_views(directory, robot_file=None, instants=8, video=True, fps=12, max_video_s=6.0):
    """Writes snapshots.png/.svg, motion.mp4 (or .gif) and view.html into the plan folder."""
    scene = load_plan(directory, robot_file)
    written = {"snapshots": write_snapshots(scene, directory, instants)}
    if video:
        written["video"] = write_video(scene, directory, fps=fps, max_video_s=max_video_s)
    written["page"] = write_page(scene, directory)
    return written


def main(argv=None):
    """The command line: `python3 -m aerom.view DIR [DIR ...] [--robot URDF] [--instants N]
    [--no-video] [--fps F] [--max-video-s S]`. Exit 2 when a folder cannot be drawn (named on stderr;
    the others are still drawn)."""
    import argparse
    ap = argparse.ArgumentParser(prog="view_case", description="The robot and its drifting base in 3D, from "
                                 "`aerom plan` output folders: snapshots.png/.svg, motion.mp4 and view.html in each.")
    ap.add_argument("dirs", nargs="+", metavar="DIR", help="a plan folder written by `aerom plan --out DIR`")
    ap.add_argument("--robot", help="the URDF (default: the one recorded in DIR/summary.json)")
    ap.add_argument("--instants", type=int, default=8, help="snapshots drawn (2..50, default 8)")
    ap.add_argument("--no-video", action="store_true", help="skip motion.mp4")
    ap.add_argument("--fps", type=int, default=12, help="video frames per second (1..60, default 12)")
    ap.add_argument("--max-video-s", type=float, default=6.0,
                    help="speed the video up so that it lasts at most this long (s, default 6)")
    a = ap.parse_args(argv)
    if not 1 <= a.fps <= 60:
        ap.error("--fps: must be in [1, 60]")
    if not (0.5 <= a.max_video_s <= 600):
        ap.error("--max-video-s: must be in [0.5, 600]")
    status = 0
    for d in a.dirs:
        if not os.path.isdir(d):
            print(f"view_case: error: {d}: not a folder", file=sys.stderr)
            status = 2
            continue
        start = time.perf_counter()
        try:
            w = write_views(d, robot_file=a.robot, instants=a.instants, video=not a.no_video,
                            fps=a.fps, max_video_s=a.max_video_s)
        except ViewError as e:
            print(f"view_case: error: {e}", file=sys.stderr)
            status = 2
            continue
        video = f", {os.path.basename(w['video'][0])} (x{w['video'][1]:.3g})" if "video" in w else ""
        print(f"{d}: snapshots.png/.svg ({len(w['snapshots'])} instants){video}, view.html "
              f"in {time.perf_counter() - start:.1f} s")
    return status


if __name__ == "__main__":
    sys.exit(main())
