#!/usr/bin/python3
"""Tests of the 3D views (aerom.view, scripts/view_case.py) on a plan with an end-effector target,
and of view.html in headless Chromium (Debian's chromium and chromium-driver, python3-selenium).

Usage (ctest): test_view.py AEROM_EXECUTABLE, with PYTHONPATH at the build's python folder and
AEROM_SOURCE_DIR set. Prints the page's first-frame time and frame rate (measured, not asserted).
"""
import base64
import io
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile

import numpy as np

import aerom
import aerom.view as view

SRC = os.environ["AEROM_SOURCE_DIR"]
AEROM = sys.argv[1]
sys.path.append(os.path.dirname(os.path.abspath(__file__)))  # checks.py, after the build's aerom
from checks import check, tally  # noqa: E402


def csv_ee(scene):
    tb = scene["table"]
    return np.column_stack([tb["ee_px"], tb["ee_py"], tb["ee_pz"]])


def independent_ee(scene, samples):
    """p_e = p_B + R(q_B) p_Be(q), from the C++ kinematics and the written base pose."""
    tb = scene["table"]
    out = []
    for k in samples:
        _, e = scene["robot"].forward_kinematics(scene["q"][k])
        w, x, y, z = tb["qw"][k], tb["qx"][k], tb["qy"][k], tb["qz"][k]
        R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                      [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                      [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
        out.append(np.array([tb["px"][k], tb["py"][k], tb["pz"][k]]) + R @ e[:3, 3])
    return np.array(out)


def test_snapshots_and_video(plan):
    r = subprocess.run(["/usr/bin/python3", os.path.join(SRC, "scripts", "view_case.py"), plan],
                       capture_output=True, text=True, env=dict(os.environ, AEROM_PYTHON_DIR=sys.path[0]))
    check(r.returncode == 0, f"view_case.py exits 0 ({r.stderr.strip()})")
    for f in ("snapshots.png", "snapshots.svg", "motion.mp4", "view.html"):
        check(os.path.getsize(os.path.join(plan, f)) > 1000, f"{f} written")
    check(os.path.getsize(os.path.join(plan, "view.html")) < 2e6, "view.html under 2 MB")
    check(not [f for f in os.listdir(plan) if f.startswith(".view-")], "no temporary file left")
    # The video: 12 frames per second over T / speed-up (T = 20 s sped up to the default 6 s: 73 frames).
    probe = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
                            "stream=nb_read_frames,r_frame_rate", "-of", "json", os.path.join(plan, "motion.mp4")],
                           capture_output=True, text=True)
    stream = json.loads(probe.stdout)["streams"][0]
    check(int(stream["nb_read_frames"]) == 73 and stream["r_frame_rate"] == "12/1",
          f"motion.mp4: 73 frames at 12 fps (got {stream})")

    scene = view.load_plan(plan)
    fig, samples = view.snapshot_figure(scene, instants=8)
    check(len(samples) == 8 and samples[0] == 0 and samples[-1] == len(scene["q"]) - 1,
          "8 instants from t = 0 to T")
    ax = fig.axes[0]
    ranges = [np.ptp(lim) for lim in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
    check(max(ranges) - min(ranges) < 1e-12 * max(ranges), f"equal axis scales ({ranges})")
    check(scene["name"] in ax.get_title() and "attitude" in ax.get_title(), "title names the case and the attitude")
    # The drawn end-effector markers and path, against the report and the C++ kinematics.
    marks = [c for c in ax.collections if c.get_gid() == "ee_snapshots"]
    check(len(marks) == 1, "one set of end-effector markers")
    drawn = np.column_stack([np.asarray(a, dtype=float) for a in marks[0]._offsets3d])
    ee_report = csv_ee(scene)[samples]
    ee_kin = independent_ee(scene, samples)
    check(np.abs(drawn - ee_report).max() < 1e-12, "markers at trajectory.csv's end-effector positions")
    check(np.abs(drawn - ee_kin).max() < 1e-9, f"markers at the kinematics' end effector ({np.abs(drawn - ee_kin).max():.2e} m)")
    path = [ln for ln in ax.lines if ln.get_gid() == "ee_path"]
    check(len(path) == 1 and np.abs(np.column_stack(path[0].get_data_3d()) - csv_ee(scene)).max() < 1e-12,
          "the path is trajectory.csv's end effector")
    # The drawn robot reaches the end effector: link 6's cylinder ends at tool0, so its cap's centre
    # vertex, placed by the chain, is the end-effector position at every instant.
    for k, e in zip(samples, ee_kin):
        robot_polys = [c for c in ax.collections if c.get_gid() == f"robot_{k}"]
        verts = np.vstack([v for v, _, _ in view.world_shapes(scene, k, [view.shape_mesh(s, 14) for s in scene["robot"].visuals])])
        check(len(robot_polys) == 1, f"robot drawn at sample {k}")
        check(np.linalg.norm(verts - e, axis=1).min() < 1e-9, f"drawn tool tip at the end effector at sample {k}")
    targets = [c for c in ax.collections if c.get_gid() == "target"]
    tgt = np.column_stack([np.asarray(a, dtype=float) for a in targets[0]._offsets3d])[0] if targets else None
    check(tgt is not None and np.abs(tgt - scene["summary"]["inputs"]["end_effector"]["target"]["position_m"]).max() < 1e-12,
          "the end-effector target drawn at the case's target")
    import matplotlib.pyplot as plt
    plt.close(fig)


def binary_stl(path, triangles):
    with open(path, "wb") as f:
        f.write(b"\0" * 80 + struct.pack("<I", len(triangles)))
        for tri in triangles:
            f.write(struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *v) for v in tri) + b"\0\0")


def test_obstacles():
    """Obstacles of summary.json's inputs as drawn: sizes and placements in the inertial frame."""
    inputs = {"obstacles": [{"name": "ball", "sphere": {"radius_m": 0.1, "position_m": [1, 2, 3]}},
                            {"name": "shelf", "box": {"size_m": [0.2, 0.4, 0.6], "position_m": [0, 0, -1],
                                                      "rpy_deg": [0, 0, 90]}}]}
    shapes = view.obstacle_shapes(inputs)
    check([s["name"] for s in shapes] == ["ball", "shelf"] and shapes[0]["kind"] == "sphere", "obstacle_shapes")
    tris, colours = view.obstacle_triangles({"obstacles": shapes}, 20)
    pts = tris.reshape(-1, 3)
    near_ball = pts[np.linalg.norm(pts - [1, 2, 3], axis=1) < 0.5]
    check(np.abs(np.linalg.norm(near_ball - [1, 2, 3], axis=1) - 0.1).max() < 1e-12, "sphere vertices on its radius")
    shelf = pts[np.linalg.norm(pts - [0, 0, -1], axis=1) < 1.0]
    # Turned 90 deg about z: the 0.2 m edge along y, the 0.4 m edge along x.
    check(np.allclose(shelf.max(axis=0) - shelf.min(axis=0), [0.4, 0.2, 0.6], atol=1e-12), "box edges after rpy")
    check(len(colours) == len(tris), "one colour per triangle")


def test_geometry(work):
    # A robot without <visual>: stand-ins for every body, each a closed mesh of the stated size.
    bare = aerom.Robot(os.path.join(SRC, "tests", "data", "extreme_mass_ratio.urdf"))
    shapes = bare.visuals
    check(len(shapes) == bare.nq + 1 and all(s["stand_in"] for s in shapes), "stand-ins for a robot without visuals")
    check(shapes[-1]["kind"] in ("box", "capsule", "sphere"), "stand-in kinds")
    for s in shapes:
        v, f = view.shape_mesh(s)
        extent = np.ptp(v, axis=0)
        if s["kind"] == "capsule":
            check(abs(extent[2] - (s["length"] + 2 * s["radius"])) < 1e-12 and abs(extent[0] - 2 * s["radius"]) < 1e-12,
                  "capsule mesh: length + 2 radius along z, 2 radius across")
        if s["kind"] == "box":
            check(np.abs(extent - s["size"]).max() < 1e-12, "box mesh: its edges")
        check(f.min() >= 0 and f.max() < len(v), "faces index the vertices")
    # An STL mesh, relative to the URDF's folder, scaled.
    os.makedirs(os.path.join(work, "meshes"))
    tet = [[(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 0, 0), (0, 1, 0), (0, 0, 1)],
           [(0, 0, 0), (0, 0, 1), (1, 0, 0)], [(1, 0, 0), (0, 1, 0), (0, 0, 1)]]
    binary_stl(os.path.join(work, "meshes", "tet.stl"), tet)
    with open(os.path.join(SRC, "tests", "data", "extreme_mass_ratio.urdf")) as f:
        xml = f.read()
    first_inertial_end = xml.index("</inertial>") + len("</inertial>")
    xml = (xml[:first_inertial_end] + '<visual><geometry><mesh filename="meshes/tet.stl" scale="0.5 0.5 2"/>'
           "</geometry></visual>" + xml[first_inertial_end:])
    urdf = os.path.join(work, "with_mesh.urdf")
    with open(urdf, "w") as f:
        f.write(xml)
    mesh_shape = [s for s in aerom.Robot(urdf).visuals if s["kind"] == "mesh"]
    check(len(mesh_shape) == 1 and mesh_shape[0]["mesh"] == os.path.join(work, "meshes", "tet.stl"),
          "mesh path resolved against the URDF's folder")
    v, f = view.shape_mesh(mesh_shape[0])
    check(len(f) == 4 and np.abs(v.max(axis=0) - [0.5, 0.5, 2]).max() < 1e-7, "STL triangles read and scaled")
    # A COLLADA mesh (Z_UP, in millimetres, as CAD exporters write it): in the file's own axes, the
    # unit applied, as the collision hull reads it and as ROS draws it.
    positions = " ".join(f"{x * 50} {y * 50} {z * 500}" for x in (-1, 1) for y in (-1, 1) for z in (-1, 1))
    faces = "0 1 3 0 3 2 4 6 7 4 7 5 0 4 5 0 5 1 2 3 7 2 7 6 0 2 6 0 6 4 1 5 7 1 7 3"
    with open(os.path.join(work, "meshes", "bar.dae"), "w") as f:
        f.write(f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="millimeter" meter="0.001"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries><geometry id="g"><mesh>
    <source id="p"><float_array id="pa" count="24">{positions}</float_array><technique_common>
      <accessor source="#pa" count="8" stride="3"><param name="X" type="float"/><param name="Y" type="float"/>
      <param name="Z" type="float"/></accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="12"><input semantic="VERTEX" source="#v" offset="0"/><p>{faces}</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g"/></node></visual_scene>
  </library_visual_scenes><scene><instance_visual_scene url="#s"/></scene>
</COLLADA>""")
    bar = dict(mesh_shape[0], mesh=os.path.join(work, "meshes", "bar.dae"), size=[1.0, 1.0, 1.0])
    v, f = view.shape_mesh(bar)
    check(len(f) == 12 and np.allclose(np.ptp(v, axis=0), [0.1, 0.1, 1.0], atol=1e-9),
          f"COLLADA read in its own axes and unit: extents {np.ptp(v, axis=0)}")
    os.remove(os.path.join(work, "meshes", "tet.stl"))
    try:
        view.shape_mesh(mesh_shape[0])
        check(False, "a missing mesh file is refused")
    except view.ViewError as e:
        check("tet.stl" in str(e) and "not found" in str(e), f"missing mesh named ({e})")
    # A package:// mesh the loader found in no ROS_PACKAGE_PATH folder stays its URI (a load warning):
    # the view names the variable.
    try:
        view.shape_mesh(dict(mesh_shape[0], mesh="package://uav_description/meshes/tet.stl"))
        check(False, "an unresolved package mesh is refused")
    except view.ViewError as e:
        check("package://uav_description/meshes/tet.stl: mesh file not found" in str(e) and "ROS_PACKAGE_PATH" in str(e),
              f"unresolved package named with the variable ({e})")
    # A folder that is not a plan: exit 2, the file named, nothing written.
    empty = os.path.join(work, "empty")
    os.makedirs(empty)
    r = subprocess.run(["/usr/bin/python3", os.path.join(SRC, "scripts", "view_case.py"), empty],
                       capture_output=True, text=True, env=dict(os.environ, AEROM_PYTHON_DIR=sys.path[0]))
    check(r.returncode == 2 and "summary.json" in r.stderr and "Traceback" not in r.stderr,
          f"a folder without a plan: exit 2 naming summary.json ({r.stderr.strip()})")
    check(os.listdir(empty) == [], "nothing written into a folder that is not a plan")
    # The same command line as `python3 -m aerom.view` (it ran nothing and exited 0).
    r = subprocess.run(["/usr/bin/python3", "-m", "aerom.view", empty], capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=sys.path[0]))
    check(r.returncode == 2 and "view_case: error:" in r.stderr and "summary.json" in r.stderr
          and "Warning" not in r.stderr and "Traceback" not in r.stderr,
          f"python3 -m aerom.view: exit 2 naming summary.json ({r.returncode}, {r.stderr.strip()})")


def canvas_pixels(driver):
    # After two animation frames: what the page drew for the last input (a slider move) is on the
    # canvas by then, not only requested (read at once, the slider test saw 0 pixels change, 2 runs in 4).
    driver.execute_async_script(
        "const done = arguments[arguments.length - 1]; requestAnimationFrame(() => requestAnimationFrame(() => done()));")
    url = driver.execute_script("return document.querySelector('#scene canvas').toDataURL('image/png')")
    from PIL import Image
    img = Image.open(io.BytesIO(base64.b64decode(url.split(",", 1)[1]))).convert("RGB")
    return np.asarray(img, dtype=np.int16)


def test_page(plan, work):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    options = webdriver.ChromeOptions()
    for a in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--use-gl=swiftshader",
              "--enable-unsafe-swiftshader", "--window-size=1200,800", f"--user-data-dir={work}/chromium"):
        options.add_argument(a)
    options.binary_location = "/usr/bin/chromium"
    options.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=options)
    try:
        page = "file://" + os.path.abspath(os.path.join(plan, "view.html"))
        driver.get_log("performance")  # drained: the browser's own start-up page is not ours
        driver.get_log("browser")
        driver.get(page)
        check(driver.execute_script("return window.aerom !== undefined && window.aerom.ready === true"), "page ready")
        scene = view.load_plan(plan)
        first = canvas_pixels(driver)
        colours = len(np.unique(first.reshape(-1, 3), axis=0))
        check(colours > 50 and (first < 250).any(), f"the canvas is not blank ({colours} colours)")
        # A user moves the slider to its end (End key on the focused range input).
        driver.find_element(By.ID, "slider").send_keys(Keys.END)
        t_shown = driver.execute_script("return window.aerom.time()")
        check(abs(t_shown - scene["table"]["t"][-1]) < 1e-12, f"slider at its end shows t_f ({t_shown})")
        last = canvas_pixels(driver)
        changed = int((np.abs(last - first).sum(axis=2) > 0).sum())
        check(changed > 100, f"moving the slider to t_f changes the picture ({changed} pixels)")
        ee_page = np.array(driver.execute_script("return window.aerom.endEffector()"))
        ee_csv = csv_ee(scene)[-1]
        check(np.abs(ee_page - ee_csv).max() < 1e-9, f"page end effector at t_f = trajectory.csv's ({np.abs(ee_page - ee_csv).max():.2e} m)")
        # At an inner sample time the page's base pose is the sample itself: the same agreement.
        k = len(scene["q"]) // 3
        driver.execute_script("window.aerom.setTime(arguments[0])", float(scene["table"]["t"][k]))
        ee_mid = np.array(driver.execute_script("return window.aerom.endEffector()"))
        check(np.abs(ee_mid - csv_ee(scene)[k]).max() < 1e-9, f"page end effector at sample {k} = trajectory.csv's")
        fps = driver.execute_async_script("const done = arguments[arguments.length - 1]; window.aerom.measureFps(2000).then(done);")
        first_ms = driver.execute_script("return window.aerom.firstFrameMs")
        size = os.path.getsize(os.path.join(plan, "view.html"))
        print(f"view.html ({size / 1e6:.2f} MB): first frame {first_ms:.0f} ms after navigation start, "
              f"{fps:.1f} frames/s while playing (headless Chromium, SwiftShader)")
        errors = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
        check(not errors, f"no console error ({errors})")
        requests = []
        for entry in driver.get_log("performance"):
            msg = json.loads(entry["message"])["message"]
            if msg["method"] == "Network.requestWillBeSent":
                requests.append(msg["params"]["request"]["url"])
        # From the page's own request on (the browser's start-up tab loads its chrome:// parts before).
        ours = requests[requests.index(page):] if page in requests else requests
        check(ours == [page], f"no network request besides the page itself ({ours})")
        # The same plan with an obstacle added to its inputs: the page draws it where the case puts it.
        posted = os.path.join(work, "with-obstacle")
        shutil.copytree(plan, posted)
        summary = json.load(open(os.path.join(posted, "summary.json")))
        summary["inputs"]["obstacles"] = [{"name": "post", "box": {"size_m": [0.1, 0.2, 0.3], "position_m": [1.0, 0.5, -1.0],
                                                                   "rpy_deg": [0, 0, 30]}}]
        with open(os.path.join(posted, "summary.json"), "w") as f:
            json.dump(summary, f)
        view.write_page(view.load_plan(posted), posted)
        driver.get("file://" + os.path.abspath(os.path.join(posted, "view.html")))
        drawn = driver.execute_script("return window.aerom.obstacles()")
        check(len(drawn) == 1 and drawn[0]["name"] == "obstacle post" and
              np.abs(np.array(drawn[0]["centre"]) - [1.0, 0.5, -1.0]).max() < 1e-6,
              f"the page draws the obstacle at its position ({drawn})")
        errors = [e for e in driver.get_log("browser") if e["level"] == "SEVERE"]
        check(not errors, f"no console error with an obstacle ({errors})")
    finally:
        driver.quit()


def main():
    work = tempfile.mkdtemp(prefix="aerom-view-")
    try:
        plan = os.path.join(work, "case4-ee")
        r = subprocess.run([AEROM, "plan", os.path.join(SRC, "examples", "case4-ee.yaml"), "--out", plan, "--quiet"],
                           capture_output=True, text=True)
        if r.returncode != 0:
            print("aerom plan failed:", r.stderr)
            return 1
        test_snapshots_and_video(plan)
        test_geometry(work)
        test_obstacles()
        test_page(plan, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return tally()


if __name__ == "__main__":
    sys.exit(main())
