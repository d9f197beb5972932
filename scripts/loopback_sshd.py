#!/usr/bin/env python3
"""A private sshd on a loopback address, for testing roslaunch's remote <machine> path for real.

    sshd = LoopbackSshd("127.77.3.2", workdir)     # generates keys, config, known_hosts
    sshd.start()                                    # /usr/sbin/sshd -D (Debian's openssh-server)
    env = sshd.client_env(os.environ)               # what a roslaunch parent needs to reach it
    ...
    sshd.stop()

Everything lives in `workdir`: a host key and a user key generated for this run (ed25519), an
sshd_config that only listens on `address:port`, accepts only that user key (AuthorizedKeysFile in the
workdir), as the current user, and a client HOME (`workdir/home`) whose ~/.ssh/config names the key and
whose ~/.ssh/known_hosts holds the generated host key. The real ~/.ssh is never read or written.

Why a client HOME: roslaunch (remoteprocess.py) reads the identity only from ~/.ssh/config (or an ssh
agent) and checks the host against ~/.ssh/known_hosts, looking the *bare address* up before paramiko
looks up `[address]:port`; both entries are written. ROSLAUNCH_SSH_UNKNOWN=1 is not needed.

Why LOGNAME: roslaunch treats every 127.x address as this computer and runs its nodes without ssh
unless the machine's `user` differs from the launching user (core.is_machine_local, via
getpass.getuser(), which reads LOGNAME first). client_env() sets LOGNAME to a name that is not the
machine's user, so the launch goes through ssh although sshd logs the same user in. On two real
computers none of this is needed (doc/readme/controller.md, "Across machines").

As root, sshd needs its privilege-separation directory /run/sshd (Debian's ssh.service creates it);
start() creates it when it is missing. As another user, sshd runs unprivileged and only that user can
log in (which is what is wanted).
"""
import getpass
import os
import shutil
import socket
import subprocess
import time

SSHD = "/usr/sbin/sshd"
SSH_KEYGEN = "/usr/bin/ssh-keygen"


class SshdError(RuntimeError):
    pass


def free_port(address):
    """A TCP port free on address now (bound and released; sshd binds it a moment later)."""
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    try:
        s.bind((address, 0))
        return s.getsockname()[1]
    finally:
        s.close()


class LoopbackSshd:
    def __init__(self, address, workdir, port=None, user=None):
        if not os.path.exists(SSHD):
            raise SshdError("%s not found: install Debian's openssh-server (scripts/install_deps.sh)" % SSHD)
        self.address = address
        self.workdir = os.path.abspath(workdir)
        self.port = port or free_port(address)
        self.user = user or getpass.getuser()
        self.home = os.path.join(self.workdir, "home")
        self.host_key = os.path.join(self.workdir, "ssh_host_ed25519_key")
        self.user_key = os.path.join(self.workdir, "id_ed25519")
        self.config = os.path.join(self.workdir, "sshd_config")
        self.pid_file = os.path.join(self.workdir, "sshd.pid")
        self.log_file = os.path.join(self.workdir, "sshd.log")
        self.proc = None
        self._prepare()

    def _keygen(self, path):
        subprocess.run([SSH_KEYGEN, "-q", "-t", "ed25519", "-N", "", "-C", "pf_tracker-test", "-f", path],
                       check=True, stdout=subprocess.DEVNULL)

    def _prepare(self):
        os.makedirs(os.path.join(self.home, ".ssh"), mode=0o700, exist_ok=True)
        for path in (self.host_key, self.user_key):
            if not os.path.exists(path):
                self._keygen(path)
        authorized = os.path.join(self.workdir, "authorized_keys")
        shutil.copyfile(self.user_key + ".pub", authorized)
        os.chmod(authorized, 0o600)
        with open(self.config, "w") as f:
            f.write("\n".join([
                "ListenAddress %s:%d" % (self.address, self.port),
                "HostKey %s" % self.host_key,
                "AuthorizedKeysFile %s" % authorized,
                "PidFile %s" % self.pid_file,
                "AllowUsers %s" % self.user,
                "PubkeyAuthentication yes",
                "PasswordAuthentication no",
                "KbdInteractiveAuthentication no",
                "PermitRootLogin prohibit-password",
                "UsePAM no",            # PAM needs root and the system's configuration
                "StrictModes no",       # the temp dir's modes are not the user's home's
                "PrintMotd no",
                "LogLevel INFO",
                ""]))
        host_pub = open(self.host_key + ".pub").read().split()[:2]
        with open(os.path.join(self.home, ".ssh", "known_hosts"), "w") as f:
            f.write("%s %s\n" % (self.address, " ".join(host_pub)))          # roslaunch's own check
            f.write("[%s]:%d %s\n" % (self.address, self.port, " ".join(host_pub)))  # paramiko's
        with open(os.path.join(self.home, ".ssh", "config"), "w") as f:
            f.write("Host %s\n  IdentityFile %s\n  User %s\n" % (self.address, self.user_key, self.user))

    def start(self, timeout_s=5.0):
        if os.geteuid() == 0 and not os.path.isdir("/run/sshd"):
            os.makedirs("/run/sshd", mode=0o755)
        check = subprocess.run([SSHD, "-t", "-f", self.config], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        if check.returncode != 0:
            raise SshdError("sshd rejects %s: %s" % (self.config, check.stdout.decode(errors="replace").strip()))
        log = open(self.log_file, "w")
        self.proc = subprocess.Popen([SSHD, "-D", "-e", "-f", self.config], stdout=log, stderr=log)
        deadline = time.time() + timeout_s
        while time.time() < deadline:
            if self.proc.poll() is not None:
                raise SshdError("sshd exited with %d: %s" % (self.proc.returncode, self.log()))
            try:
                socket.create_connection((self.address, self.port), timeout=0.2).close()
                return
            except OSError:
                time.sleep(0.05)
        raise SshdError("sshd did not listen on %s:%d within %.0f s: %s"
                        % (self.address, self.port, timeout_s, self.log()))

    def log(self):
        try:
            return open(self.log_file).read()
        except OSError:
            return ""

    def client_env(self, base, launcher_name="pf_launcher"):
        """The environment of a roslaunch parent that reaches this sshd through paramiko."""
        env = dict(base)
        env["ROS_HOME"] = base.get("ROS_HOME", os.path.join(base.get("HOME", "/root"), ".ros"))
        env["HOME"] = self.home
        env["LOGNAME"] = env["USER"] = launcher_name if launcher_name != self.user else launcher_name + "_"
        env.pop("SSH_AUTH_SOCK", None)  # only the generated key, never the user's agent
        return env

    def write_env_loader(self, path, workspace_env_sh, exports):
        """An env-loader script (roslaunch <machine env-loader=...>): exports, then the workspace's
        catkin env.sh, which sources devel/setup.sh and execs the roslaunch child it is given."""
        lines = ["#!/bin/sh", "# generated by loopback_sshd.py: the remote side's ROS environment"]
        lines += ["export %s='%s'" % (k, v) for k, v in sorted(exports.items())]
        lines += ['exec %s "$@"' % workspace_env_sh, ""]
        with open(path, "w") as f:
            f.write("\n".join(lines))
        os.chmod(path, 0o755)
        return path

    def stop(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=3.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.proc = None
