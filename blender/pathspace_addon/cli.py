# SPDX-License-Identifier: MIT OR Apache-2.0
"""Running the `pathspace` command line: render and inspect command lines, and a process
wrapper that can be polled and stopped (SIGINT: pathspace writes the image rendered so far)."""

import json
import os
import signal
import subprocess
import tempfile
import time

from . import preferences


class CliError(RuntimeError):
    pass


def binary():
    b = preferences.binary_path()
    if not b:
        raise CliError("pathspace binary not found: set it in the add-on preferences "
                       "(or put 'pathspace' on PATH)")
    return b


_INTEGRATORS = {}


def integrators():
    """The integrators the binary offers (`pathspace render --help`'s possible values of
    --integrator), e.g. ['pt', 'lt', 'sppm'] (and 'bdpt' where the build has it)."""
    b = binary()
    if b not in _INTEGRATORS:
        rc, out, _err = run([b, "render", "--help"])
        found, inside = [], False
        for line in out.splitlines():
            t = line.strip()
            if t.startswith("--integrator"):
                inside = True
            elif inside and t.startswith("- ") and ":" in t:
                found.append(t[2:].split(":", 1)[0].strip())
            elif inside and t.startswith("--"):
                break
        _INTEGRATORS[b] = found or ["pt", "lt", "sppm"]
    return _INTEGRATORS[b]


def render_args(settings, scene_xml, output, *, width, height, layers=(), edits=None,
                frame=None, fps=24.0, time_s=None, preview=None, integrator=None,
                samples=None, time_limit=None):
    """The `pathspace render` command line for the add-on's settings (a PathspaceSettings or
    anything with the same attributes)."""
    s = settings
    args = [binary(), "render", scene_xml, "--quiet",
            "--integrator", integrator or s.integrator,
            "--spp", str(samples or s.samples),
            "--max-depth", str(s.max_depth),
            "--width", str(width), "--height", str(height),
            "--seed", str(s.seed)]
    if s.threads:
        args += ["--threads", str(s.threads)]
    if s.photons and (integrator or s.integrator) in {"lt", "sppm"}:
        args += ["--photons", str(s.photons)]
    if (integrator or s.integrator) == "sppm":
        if s.radius > 0:
            args += ["--radius", repr(float(s.radius))]
        if s.nee:
            args.append("--nee")
    limit = time_limit if time_limit is not None else s.time_limit
    if limit and limit > 0:
        args += ["--time-limit", repr(float(limit))]
    for layer in layers:
        args += ["--layer", layer]
    if edits:
        args += ["--edits", edits]
        if frame is not None and frame >= 0:
            args += ["--frame", str(frame), "--fps", repr(float(fps))]
        elif time_s is not None:
            args += ["--time", repr(float(time_s))]
    if preview:
        args += ["--preview", preview]
    args += ["-o", output]
    return args


class Process:
    """A running pathspace command: poll(), stop(), wait()."""

    def __init__(self, args, cwd=None):
        self.args = list(args)
        self.start = time.monotonic()
        # Output goes to files, not pipes: a chatty run cannot block on a full pipe while it
        # is polled.
        self._files = (tempfile.TemporaryFile("w+"), tempfile.TemporaryFile("w+"))
        self.proc = subprocess.Popen(self.args, cwd=cwd, stdout=self._files[0],
                                     stderr=self._files[1], stdin=subprocess.DEVNULL, text=True)
        self._out = self._err = None

    def running(self):
        return self.proc.poll() is None

    def elapsed(self):
        return time.monotonic() - self.start

    def stop(self):
        """Ask pathspace to stop and write the image rendered so far (SIGINT; on Windows,
        where a child cannot be sent one, it is terminated)."""
        if self.running():
            try:
                if os.name == "nt":
                    self.proc.terminate()
                else:
                    self.proc.send_signal(signal.SIGINT)
            except (ProcessLookupError, OSError):
                pass

    def kill(self):
        if self.running():
            self.proc.kill()

    def wait(self, timeout=None):
        try:
            self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        if self._out is None:
            out = []
            for f in self._files:
                f.seek(0)
                out.append(f.read())
                f.close()
            self._out, self._err = out
        return self.proc.returncode

    @property
    def stdout(self):
        return self._out or ""

    @property
    def stderr(self):
        return self._err or ""

    def error_line(self):
        lines = [ln for ln in self.stderr.splitlines() if ln.strip() and not ln.startswith("warning")]
        return lines[-1] if lines else f"pathspace exited with code {self.proc.returncode}"


def run(args, cwd=None, timeout=None):
    """Run to completion: (returncode, stdout, stderr)."""
    p = subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=timeout,
                       stdin=subprocess.DEVNULL)
    return p.returncode, p.stdout, p.stderr


def inspect(scene_xml, *, region=None, objects=None, side="light", rank="contribution", top=8,
            iterations=16, width=None, height=None, seed=0, threads=0):
    """`pathspace inspect --json`: the parsed result object."""
    args = [binary(), "inspect", scene_xml, "--json", "--side", side, "--rank", rank,
            "--top", str(top), "--iterations", str(iterations), "--seed", str(seed)]
    if region:
        args += ["--region", region]
    if objects:
        args += ["--objects", ",".join(objects)]
    if width and height:
        args += ["--width", str(width), "--height", str(height)]
    if threads:
        args += ["--threads", str(threads)]
    rc, out, err = run(args)
    if rc != 0:
        lines = [ln for ln in err.splitlines() if ln.strip()]
        raise CliError(lines[-1] if lines else f"pathspace inspect exited with code {rc}")
    return json.loads(out)


def workdir(scene, blend_path):
    """The folder renders export into: the setting, a `pathspace` folder beside the .blend, or
    a `pathspace` folder in the temporary directory."""
    import bpy
    if scene.pathspace.work_dir:
        d = bpy.path.abspath(scene.pathspace.work_dir)
    elif blend_path:
        d = os.path.join(os.path.dirname(blend_path), "pathspace")
    else:
        d = os.path.join(bpy.app.tempdir or "/tmp", "pathspace")
    os.makedirs(d, exist_ok=True)
    return d
