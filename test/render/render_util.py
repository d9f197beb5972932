"""Helpers of the offscreen rviz tests and of the screenshot tool: a private Xvfb display, rviz on it,
the control panel's layout topic (button rectangles, render-panel rectangle, camera matrix), world to
pixel projection, colour search in screenshots, and xdotool clicks.

Only the standard library, PIL and numpy; rospy where ROS is needed."""
import colorsys
import json
import os
import shutil
import signal
import subprocess
import time

import numpy as np
from PIL import Image

SCREEN = "1280x800x24"
LAYOUT_TOPIC = "/rviz/pf_tracker_control/layout"  # for rviz started with start_rviz(..., name="rviz")


def layout_topic(rviz_name):
    return "/%s/pf_tracker_control/layout" % rviz_name


class Xvfb:
    """A private X server; picks a free display number itself (-displayfd)."""

    def __init__(self, screen=SCREEN):
        if shutil.which("Xvfb") is None:
            raise RuntimeError("Xvfb not installed (apt-get install xvfb; scripts/install_deps.sh)")
        read_fd, write_fd = os.pipe()
        self.proc = subprocess.Popen(["Xvfb", "-displayfd", str(write_fd), "-screen", "0", screen,
                                      "-nolisten", "tcp", "+extension", "GLX"],
                                     pass_fds=(write_fd,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.close(write_fd)
        with os.fdopen(read_fd) as f:
            number = f.readline().strip()
        if not number:
            self.proc.kill()
            raise RuntimeError("Xvfb did not report a display number")
        self.display = ":" + number

    def env(self):
        env = dict(os.environ)
        env["DISPLAY"] = self.display
        env.setdefault("LIBGL_ALWAYS_SOFTWARE", "1")
        env.setdefault("XDG_RUNTIME_DIR", "/tmp/runtime-%d" % os.getuid())
        os.makedirs(env["XDG_RUNTIME_DIR"], mode=0o700, exist_ok=True)
        return env

    def stop(self):
        stop_process(self.proc)


def stop_process(proc, timeout_s=5.0):
    if proc is None or proc.poll() is not None:
        return
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def start_rviz(env, config, log_path, name="rviz"):
    """rviz with a fixed node name (so the panel's topic is layout_topic(name))."""
    log = open(log_path, "w")
    return subprocess.Popen(["rviz", "-d", config, "__name:=" + name], env=env, stdout=log, stderr=subprocess.STDOUT)


def screenshot(env, path):
    """The whole X screen (there is no window manager: rviz's window is the screen's content)."""
    subprocess.run(["import", "-window", "root", path], env=env, check=True, timeout=30)
    return np.asarray(Image.open(path).convert("RGB"))


def click(env, x, y):
    # no --sync: it waits forever when the pointer is already there
    subprocess.run(["xdotool", "mousemove", str(int(x)), str(int(y)), "sleep", "0.1", "click", "1"],
                   env=env, check=True, timeout=10)


def key(env, keys):
    subprocess.run(["xdotool", "key", keys], env=env, check=True, timeout=10)


class Layout:
    """The control panel's layout message, parsed."""

    def __init__(self, text):
        self.raw = json.loads(text)
        self.buttons = self.raw.get("buttons", {})
        self.drones = self.raw.get("drones", {})
        self.status = self.raw.get("status", "")
        self.render_panel = self.raw.get("render_panel")
        m = self.raw.get("view_projection")
        self.view_projection = np.array(m, dtype=float).reshape(4, 4) if m else None

    def button(self, name):
        """(centre_x, centre_y, enabled, text) of the button with this object name."""
        x, y, w, h, enabled, text = self.buttons[name]
        return x + w / 2.0, y + h / 2.0, enabled, text

    def project(self, p_W):
        """Screen pixel (x, y) of world point p_W, or None when behind the camera or off the view."""
        if self.view_projection is None or self.render_panel is None:
            return None
        clip = self.view_projection.dot(np.array([p_W[0], p_W[1], p_W[2], 1.0]))
        if clip[3] <= 1e-9:
            return None
        ndc = clip[:3] / clip[3]
        rx, ry, rw, rh = self.render_panel
        x = rx + (ndc[0] + 1.0) / 2.0 * rw
        y = ry + (1.0 - ndc[1]) / 2.0 * rh
        if not (rx <= x < rx + rw and ry <= y < ry + rh):
            return None
        return x, y


def hue_mask(image, rgb, hue_tol_deg=14.0, min_sat=0.45, min_val=0.25):
    """Pixels whose hue is within hue_tol_deg of the colour rgb (components 0..1) and saturated.
    Shading changes brightness, not hue, so this finds a lit marker of that colour."""
    target_h = colorsys.rgb_to_hsv(*rgb)[0] * 360.0
    f = image.astype(float) / 255.0
    mx = f.max(axis=2)
    mn = f.min(axis=2)
    delta = mx - mn
    sat = np.where(mx > 0, delta / np.maximum(mx, 1e-9), 0)
    r, g, b = f[..., 0], f[..., 1], f[..., 2]
    d = np.maximum(delta, 1e-9)
    h = np.where(mx == r, ((g - b) / d) % 6, np.where(mx == g, (b - r) / d + 2, (r - g) / d + 4)) * 60.0
    diff = np.abs((h - target_h + 180.0) % 360.0 - 180.0)
    return (diff <= hue_tol_deg) & (sat >= min_sat) & (mx >= min_val)


def colour_fraction_near(image, rgb, xy, radius_px, **kw):
    """Fraction of the pixels within radius_px of xy that have colour rgb's hue."""
    x, y = int(round(xy[0])), int(round(xy[1]))
    h, w = image.shape[:2]
    x0, x1, y0, y1 = max(0, x - radius_px), min(w, x + radius_px + 1), max(0, y - radius_px), min(h, y + radius_px + 1)
    if x0 >= x1 or y0 >= y1:
        return 0.0
    patch = image[y0:y1, x0:x1]
    yy, xx = np.mgrid[y0:y1, x0:x1]
    disc = (xx - x) ** 2 + (yy - y) ** 2 <= radius_px ** 2
    return float((hue_mask(patch, rgb, **kw) & disc).sum()) / float(disc.sum())


def colour_count_near(image, rgb, xy, radius_px, **kw):
    """Number of pixels within radius_px of xy that have colour rgb's hue (for thin lines)."""
    x, y = int(round(xy[0])), int(round(xy[1]))
    h, w = image.shape[:2]
    x0, x1, y0, y1 = max(0, x - radius_px), min(w, x + radius_px + 1), max(0, y - radius_px), min(h, y + radius_px + 1)
    if x0 >= x1 or y0 >= y1:
        return 0
    return int(hue_mask(image[y0:y1, x0:x1], rgb, **kw).sum())


def wait_for(predicate, timeout_s, period_s=0.1):
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(period_s)
    return predicate()
