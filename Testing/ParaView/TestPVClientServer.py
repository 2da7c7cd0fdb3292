"""pvpython client, pvserver on loopback (1 rank, then 2 MPI ranks), both started and
stopped here: the plugin loads on both sides, the client selects the representation and
the isovalue, and the server-rendered image matches the pvbatch baseline of the same
scene (headsq, iso 500).

    pvpython TestPVClientServer.py --pvserver PVSERVER --mpiexec MPIEXEC \
        PLUGIN_DIR DATA_DIR BASELINE_DIR TEMP_DIR
"""
import argparse
import os
import shutil
import socket
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from paraview import simple  # noqa: E402

import pbvr_pvtest as T  # noqa: E402
import pbvr_scene as S  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--pvserver", default="pvserver")
ap.add_argument("--mpiexec", default="mpiexec")
ap.add_argument("plugin_dir")
ap.add_argument("data_dir")
ap.add_argument("baseline_dir")
ap.add_argument("temp_dir")
args = ap.parse_args()
plugin = T.plugin_library(os.path.abspath(args.plugin_dir))
out = os.path.join(os.path.abspath(args.temp_dir), "paraview-client-server")
os.makedirs(out, exist_ok=True)
failures = []


def check(name, cond, detail=""):
    print("%s: %s %s" % ("ok" if cond else "FAIL", name, detail), flush=True)
    if not cond:
        failures.append(name + " " + detail)


def free_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(ranks, port):
    cmd = [args.pvserver, "--server-port=%d" % port, "--timeout=3"]  # minutes: never outlives a hung test
    if ranks > 1:
        cmd = [args.mpiexec, "--allow-run-as-root", "--oversubscribe", "-np", str(ranks)] + cmd
    print("starting:", " ".join(cmd), flush=True)
    # pvpython is itself an MPI singleton: mpiexec must not inherit its Open MPI/PMIx
    # environment, or it tries to join that job and never starts the ranks.
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_", "OPAL_"))}
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env)
    ready = threading.Event()

    def pump():
        for line in proc.stdout:
            sys.stdout.write("  [pvserver] " + line)
            if "Accepting connection" in line:
                ready.set()

    threading.Thread(target=pump, daemon=True).start()
    if not ready.wait(120):
        proc.kill()
        raise SystemExit("pvserver did not accept connections within 120 s")
    return proc


def stop_server(proc):
    try:
        proc.wait(10)  # the server may exit by itself once the client has disconnected
    except subprocess.TimeoutExpired:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()


for ranks in (1, 2):
    port = free_port()
    server = start_server(ranks, port)
    try:
        simple.Connect("localhost", port)
        simple.LoadPlugin(plugin, remote=True, ns=globals())
        simple.LoadPlugin(plugin, remote=False, ns=globals())
        view = S.make_view()
        head = S.open_headsq(args.data_dir)
        rep = S.show_isosurface(head, view, "CT", 500.0)
        check("%d rank(s): representation selected" % ranks, rep.Representation == S.REPRESENTATION)
        S.side_camera(view, head.GetDataInformation().GetBounds(), azimuth=30, elevation=10)
        png = S.save(view, os.path.join(out, "rendered.png"))
        # The same scene as TestPVBatchIsosurface's PVBatchHeadsq500.png.
        named = os.path.join(out, "PVBatchHeadsq500.png")
        shutil.copy(png, named)
        err = T.compare_with_baseline(named, args.baseline_dir, os.path.join(out, "ranks%d" % ranks))
        check("%d rank(s): image = pvbatch baseline" % ranks, err is None, err or "")
        S.release(view)
        simple.Disconnect()
    finally:
        stop_server(server)
    check("%d rank(s): pvserver stopped" % ranks, server.poll() is not None)

if failures:
    print("FAILED:\n  " + "\n  ".join(failures))
    sys.exit(1)
print("all checks passed")
