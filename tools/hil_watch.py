"""tools/hil_watch.py - the live session of tools/hil --watch (issue 20), run inside the private
network namespace that tools/hil starts with tools/netns-run:

  Xvfb (only when there is no $DISPLAY) -> lcm-logger -> lcm-spy (tools/spy --table: SpyProbe
  writes lcm-spy's channel table to spy_table.tsv) -> armctl against the in-process simulated robot
  with LCM on, paced by its own loop (--pace) -> the session (an interactive shell, a --watch-cmd command or a stdin
  script) where armcmd reaches the running controller -> screenshot (Xvfb) -> SIGINT to armctl
  (it writes its summary) -> everything stopped.

Pacing: in lockstep the in-process robot answers at once, so the run would go as fast as the CPU
lets it; armctl --pace SPEED starts cycle n no sooner than n x period / SPEED after the first (its
own loop: an outside pacer that read ARM_JOINT_STATE off the bus went blind whenever a loaded host
dropped telemetry, and the run raced ahead). A monitor here records the lag and lead seen on the
bus. The numbers are those of any lockstep run (the CAN traffic is the clock). --mode realtime instead runs
armctl's own real-time loop (speed 1 only).

Also here: the LCM datagram reader (udpm, short messages) that the pacer and `tools/hil
--traj-wait` use, so shell scripts in the session can wait for a goal's ARM_TRAJ_STATUS.
"""
import os
import re
import shutil
import signal
import socket
import struct
import subprocess
import sys
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LCM_MAGIC_SHORT = 0x4C433032  # "LC02": a message in one datagram
TRAJ_STATES = {0: "idle", 1: "running", 2: "done", 3: "aborted", 4: "rejected"}


# ---- the LCM bus, read directly (no LCM Python module on this machine) ----------------------

def lcm_socket(url, timeout=0.1):
    """A UDP socket joined to the multicast group of an udpm://ADDR:PORT?... URL."""
    m = re.match(r"^udpm://([0-9.]+):([0-9]+)", url or "")
    if not m:
        raise ValueError("LCM URL '%s' is not udpm://ADDR:PORT" % url)
    addr, port = m.group(1), int(m.group(2))
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM, socket.IPPROTO_UDP)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    if hasattr(socket, "SO_REUSEPORT"):
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEPORT, 1)
    s.bind(("", port))
    s.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP,
                 socket.inet_aton(addr) + socket.inet_aton("0.0.0.0"))
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    s.settimeout(timeout)
    return s


def lcm_recv(s):
    """(channel, payload) of the next short LCM message, None on timeout or another datagram."""
    try:
        pkt = s.recv(65536)
    except socket.timeout:
        return None
    if len(pkt) < 9 or struct.unpack(">I", pkt[:4])[0] != LCM_MAGIC_SHORT:
        return None
    nul = pkt.find(b"\0", 8)
    if nul < 0:
        return None
    return pkt[8:nul].decode("ascii", "replace"), pkt[nul + 1:]


def utime_of(payload):
    """The first field (int64 utime) of an armlcm message: after the 8-byte fingerprint."""
    return struct.unpack(">q", payload[8:16])[0] if len(payload) >= 16 else None


def traj_of(payload):
    """(utime, goal_id, state name, progress, reason) of a trajectory_status_t payload."""
    if len(payload) < 8 + 8 + 4 + 1 + 8:
        return None
    ut, gid, st, prog = struct.unpack(">qibd", payload[8:8 + 21])
    reason = ""
    tail = 8 + 21 + 3 * 8 + 2 * 7 * 8 + 2 * 8  # time_s, duration_s, path_length_m, 2 poses, 2 errors
    if len(payload) >= tail + 4:
        n = struct.unpack(">i", payload[tail:tail + 4])[0]
        reason = payload[tail + 4:tail + 4 + max(0, n - 1)].decode("utf-8", "replace")
    return ut, gid, TRAJ_STATES.get(st, "state %d" % st), prog, reason


def traj_wait(url, goal_id, timeout_s, until="done", progress=0.0, out=sys.stdout):
    """Waits for ARM_TRAJ_STATUS of goal_id to reach done/rejected/aborted (or, until="running",
    to be running with progress >= progress). Prints each new state of that goal; 0 when it got
    there, 1 when rejected or aborted, 3 on timeout."""
    s = lcm_socket(url)
    t0 = time.time()
    last = None
    while time.time() - t0 < timeout_s:
        m = lcm_recv(s)
        if m is None or m[0] != "ARM_TRAJ_STATUS":
            continue
        t = traj_of(m[1])
        if t is None or t[1] != goal_id:
            continue
        if t[2] != last:
            out.write("ARM_TRAJ_STATUS goal %d: %s (progress %.3f, t %.3f s)%s\n" %
                      (goal_id, t[2], t[3], t[0] / 1e6, (": " + t[4]) if t[4] else ""))
            out.flush()
            last = t[2]
        if t[2] == until and (until != "running" or t[3] >= progress):
            if until == "running" and progress > 0:
                out.write("ARM_TRAJ_STATUS goal %d: running, progress %.3f >= %.3f\n" % (goal_id, t[3], progress))
            return 0
        if t[2] in ("done", "rejected", "aborted"):
            return 1
    out.write("ARM_TRAJ_STATUS goal %d: no end within %.0f s (last state: %s)\n" % (goal_id, timeout_s, last))
    return 3


# ---- the pacer ------------------------------------------------------------------------

class PaceMonitor(threading.Thread):
    """Watches the simulated time of armctl's ARM_JOINT_STATE messages against speed x wall time
    (armctl --pace does the pacing, in its own loop): the largest lag behind and lead ahead of the
    wall clock, as seen on the bus."""

    def __init__(self, url, speed):
        super().__init__(daemon=True)
        self.sock = lcm_socket(url, timeout=0.05)
        self.speed = speed
        self.stop = threading.Event()
        self.max_lag_s = 0.0
        self.max_lead_s = 0.0

    def run(self):
        u0 = w0 = None
        while not self.stop.is_set():
            m = lcm_recv(self.sock)
            if m is None or m[0] != "ARM_JOINT_STATE":
                continue
            u = utime_of(m[1])
            if u is None:
                continue
            now = time.monotonic()
            if u0 is None:
                u0, w0 = u, now
            ahead = (u - u0) / 1e6 / self.speed - (now - w0)
            self.max_lag_s = max(self.max_lag_s, -ahead)
            self.max_lead_s = max(self.max_lead_s, ahead)

    def finish(self):
        self.stop.set()


# ---- the session -------------------------------------------------------------------------

def start_xvfb(geometry, logpath, env):
    """Starts Xvfb on a display it picks itself (-displayfd: the first free one, so
    concurrent sessions never collide) and waits until it serves. Returns (process, ":N") or
    (None, message)."""
    r, w = os.pipe()
    p = subprocess.Popen(["Xvfb", "-displayfd", str(w), "-screen", "0", geometry, "-nolisten", "tcp"],
                         pass_fds=(w,), stdout=subprocess.DEVNULL, stdin=subprocess.DEVNULL,
                         stderr=open(logpath, "w"), env=env)
    os.close(w)
    with os.fdopen(r) as fh:
        num = fh.readline().strip()  # written once the server is ready; EOF if it died
    if not num.isdigit():
        if p.poll() is None:
            p.kill()
        p.wait()
        return None, "Xvfb did not start (see %s)" % logpath
    return p, ":" + num


def wait_for(pred, timeout, step=0.1):
    t0 = time.time()
    while time.time() - t0 < timeout:
        if pred():
            return True
        time.sleep(step)
    return pred()


def spy_rows(table):
    """lcm-spy's channel table as SpyProbe wrote it: [{channel, type, num_msgs, hz, undecodable,
    x, y}], None while it has not been written."""
    try:
        lines = open(table).read().splitlines()
    except OSError:
        return None
    if not lines or not lines[-1].startswith("#end"):
        return None
    head = lines[0].split("\t")
    return [dict(zip(head, ln.split("\t"))) for ln in lines[1:-1]]


def open_detail(channel, table, log, env):
    """Double-clicks channel's row in lcm-spy's table (xdotool, at the row's screen position from
    SpyProbe), waits for its detail window and lays the two out (table on top, detail below, as
    in docs/img/lcm-spy.png). Returns the detail window's id or None."""
    rows = []

    def listed():
        rows[:] = [r for r in (spy_rows(table) or []) if r["channel"] == channel and int(r["x"]) >= 0]
        return bool(rows)
    if not wait_for(listed, 15, 0.25):
        log.write("watch: %s is not in lcm-spy's table\n" % channel)
        return None

    def search(name):
        r = subprocess.run(["xdotool", "search", "--name", name], capture_output=True, text=True, env=env)
        return r.stdout.split()
    main = search("^LCM Spy$")
    if main:
        subprocess.run(["xdotool", "windowmove", main[0], "0", "0", "windowsize", main[0], "800", "190"],
                       stderr=subprocess.DEVNULL, env=env)
        time.sleep(1.0)  # the table re-laid out: the row's place comes from the next SpyProbe dump
        listed()
    subprocess.run(["xdotool", "mousemove", rows[0]["x"], rows[0]["y"], "click", "--repeat", "2", "--delay", "100",
                    "1"], stderr=subprocess.DEVNULL, env=env)
    win = []

    def found():
        win[:] = search("^%s$" % channel)
        return bool(win)
    if not wait_for(found, 10, 0.25):
        return None
    subprocess.run(["xdotool", "windowmove", win[0], "0", "195", "windowsize", win[0], "800", "705"],
                   stderr=subprocess.DEVNULL, env=env)
    return win[0]


def session(run_dir, scen, ctl_cmd, build, url, opts):
    """The live session (opts: speed, mode, cmd, spy, detail, headless, wait_s). Returns a dict for
    inner.json."""
    env = dict(os.environ)
    env["LCM_DEFAULT_URL"] = url
    env["PATH"] = os.path.join(build, "bin") + ":" + os.path.join(ROOT, "tools") + ":" + env.get("PATH", "")
    env["HIL_RUN_DIR"] = run_dir
    env.setdefault("ASAN_OPTIONS", "detect_leaks=0:abort_on_error=0")
    res = {"transport": "inproc", "ok": False, "message": "", "watch": True,
           "controller_cmd": " ".join(ctl_cmd), "speed": opts["speed"]}
    procs = []
    log = sys.stderr
    table = os.path.join(run_dir, "spy_table.tsv")
    ctl = None
    pacer = None
    t0 = time.time()

    def start(name, argv, **kw):
        p = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stdin=subprocess.DEVNULL,
                             stderr=open(os.path.join(run_dir, name + ".log"), "w"), env=env, **kw)
        procs.append((name, p))
        return p
    try:
        headless = not env.get("DISPLAY") or opts["headless"]
        if not headless and env["DISPLAY"].split(":")[0] not in ("", "unix"):
            # a TCP display (ssh -X: localhost:10) is the host's loopback, not the namespace's
            log.write("watch: $DISPLAY %s is a network display, unreachable from the run's namespace: "
                      "lcm-spy under Xvfb instead\n" % env["DISPLAY"])
            headless = True
        if opts["spy"] and headless:
            if not shutil.which("Xvfb"):
                res["message"] = "no $DISPLAY and no Xvfb (apt-get install xvfb) for lcm-spy"
                return res
            xp, dpy = start_xvfb("800x900x24", os.path.join(run_dir, "xvfb.log"), env)
            if xp is None:
                res["message"] = dpy
                return res
            procs.append(("xvfb", xp))
            env["DISPLAY"] = dpy
        res["display"] = env.get("DISPLAY") if opts["spy"] else None
        res["headless"] = headless
        if shutil.which("lcm-logger"):
            start("logger", ["lcm-logger", "--lcm-url=" + url, "-q", "-f", os.path.join(run_dir, "run.lcmlog")])
        if opts["spy"]:
            start("spy", [os.path.join(ROOT, "tools", "spy"), "--lcm-url=" + url, "--table", table, build])
            if not wait_for(lambda: spy_rows(table) is not None, 40, 0.25):
                res["message"] = "lcm-spy did not come up (see spy.log)"
                return res
        time.sleep(0.3)  # the logger subscribes before the first status
        mode = opts["mode"] or "lockstep"
        pace = ["--pace", "%g" % opts["speed"]] if mode == "lockstep" else []
        ctl = start("armctl", ctl_cmd + ["--scenario", scen, "--can", "inproc", "--lcm-url", url, "--mode", mode,
                                         "--summary", os.path.join(run_dir, "ctl.json"),
                                         "--trace", os.path.join(run_dir, "trace.csv"), "--trace-decimation", "1"]
                    + pace)
        if mode == "lockstep":
            pacer = PaceMonitor(url, opts["speed"])
            pacer.start()
        # the prompt comes once the scenario's own goals are done and the arm holds (armctl.log)
        alog = os.path.join(run_dir, "armctl.log")
        n_goals = opts["n_goals"]

        def scenario_done():
            if ctl.poll() is not None:
                return True
            txt = open(alog).read()
            return txt.count("(goal_done)") >= n_goals and "hold (enable)" in txt
        if not opts.get("early"):
            wait_for(scenario_done, opts["wait_s"], 0.1)
        if ctl.poll() is not None:
            res["message"] = "armctl exited %d during the scenario (see armctl.log)" % ctl.returncode
            return res
        log.write("watch: %s runs (%s, speed %g); lcm-spy on %s%s; LCM %s\n" %
                  (os.path.basename(scen), mode, opts["speed"], env.get("DISPLAY", "-"),
                   " (Xvfb: screenshot at the end)" if opts["spy"] and headless else "", url))
        if opts["detail"] and opts["spy"]:
            res["detail_window"] = open_detail(opts["detail"], table, log, env)
            if res["detail_window"] is None:
                log.write("watch: the %s detail window did not open\n" % opts["detail"])
        in_session = threading.Event()
        in_session.set()

        def tell_end():
            ctl.wait()
            if in_session.is_set():
                log.write("\nwatch: armctl ended (exit %d: the scenario's tail_s is over): the run is done, "
                          "exit the session\n" % ctl.returncode)
        threading.Thread(target=tell_end, daemon=True).start()
        if opts["cmd"] is not None:
            sh = subprocess.run(["bash", "-c", opts["cmd"]], env=env, cwd=ROOT)
        elif sys.stdin.isatty():
            log.write("watch: a shell with armcmd on PATH and LCM_DEFAULT_URL set; e.g.\n"
                      "  armcmd --joints N goal --to X,Y,Z --speed 0.05 --id 5 && hil-wait 5   (N: the arm's joints)\n"
                      "  armcmd home | idle | estop   (an E-stop ends a scenario run 0.5 s later)\n"
                      "  import -window root $HIL_RUN_DIR/now.png   (a screenshot, under Xvfb)\n"
                      "The controller takes goals for %g simulated s after the scenario; exit (Ctrl-D) ends "
                      "the session.\n" % opts.get("watch_time", 60))
            rc = os.path.join(run_dir, "watch.bashrc")
            with open(rc, "w") as fh:
                fh.write("PS1='hil-watch> '\nhil-wait() { %s --traj-wait \"$1\" --timeout \"${2:-60}\"; }\n" %
                         os.path.join(ROOT, "tools", "hil"))
            sh = subprocess.run(["bash", "--rcfile", rc, "-i"], env=env, cwd=ROOT)
        else:
            sh = subprocess.run(["bash", "-s"], env=env, cwd=ROOT, stdin=sys.stdin)
        in_session.clear()
        res["session_exit"] = sh.returncode
        if opts["spy"]:
            time.sleep(1.0)  # one more table dump after the last messages
            rows = spy_rows(table) or []
            res["spy_channels"] = rows
            if headless and shutil.which("import"):
                r = subprocess.run(["import", "-display", env["DISPLAY"], "-window", "root",
                                    os.path.join(run_dir, "spy.png")], capture_output=True, text=True)
                if r.returncode != 0:
                    log.write("watch: screenshot failed: %s\n" % r.stderr.strip())
        if pacer:
            pacer.finish()
            res["paced_max_lead_s"] = round(pacer.max_lead_s, 3)
            res["paced_max_lag_s"] = round(pacer.max_lag_s, 3)
        ctl.send_signal(signal.SIGINT)
        try:
            ctl.wait(timeout=30)
        except subprocess.TimeoutExpired:
            ctl.kill()
            ctl.wait()
        res["armctl_exit"] = ctl.returncode
        if not os.path.exists(os.path.join(run_dir, "ctl.json")):
            res["message"] = "armctl exited %d without a summary (see armctl.log)" % ctl.returncode
            return res
        res["ok"] = True
        return res
    finally:
        if pacer:
            pacer.finish()
        for name, p in reversed(procs):
            if p.poll() is None:
                p.send_signal(signal.SIGINT if name != "armctl" else signal.SIGKILL)
                try:
                    p.wait(timeout=5)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        res["wall_s"] = round(time.time() - t0, 3)


def ink(png, box):
    """The darkest pixel (0 black .. 1 white) inside box "X,Y,W,H" of a PNG (ImageMagick), None
    when it cannot be read: text drawn there makes it dark, an empty cell stays at the background."""
    try:
        x, y, w, h = [int(v) for v in box.split(",")]
    except ValueError:
        return None
    if w <= 0 or h <= 0 or x < 0 or y < 0:
        return None
    r = subprocess.run(["convert", png, "-crop", "%dx%d+%d+%d" % (w, h, x, y), "+repage", "-colorspace", "Gray",
                        "-format", "%[fx:minima]", "info:"], capture_output=True, text=True)
    try:
        return float(r.stdout.strip())
    except ValueError:
        return None


def screenshot_check(png, rows):
    """[(channel, darkest pixel of its Type cell)] for lcm-spy's rows, plus the row below the last
    (which must be empty: that is what makes the check able to tell text from background)."""
    out = [(r["channel"], ink(png, r.get("box", ""))) for r in rows]
    if rows and rows[-1].get("box"):
        x, y, w, h = [int(v) for v in rows[-1]["box"].split(",")]
        out.append(("(empty row below)", ink(png, "%d,%d,%d,%d" % (x, y + h, w, h))))
    return out
