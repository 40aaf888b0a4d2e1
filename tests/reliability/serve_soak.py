#!/usr/bin/env python3
"""Soak test of `sgdb serve` under many misbehaving clients (issue 20).

    python3 serve_soak.py SGDB_BINARY WORKDIR [--clients 8] [--seconds 20] [--seed 1]

Starts one `sgdb serve --db WORKDIR/soak.db --port 0` (loopback only) on the
bundled home scene and N client processes (this script with --client).  Each
client loops: connect, open_episode on the home scene (near a random object),
then apply random valid "move LABEL ID" subtasks (objects of the scene that
are in a room), writing every acknowledged (episode, stage) to its own file
with flush + fsync before it goes on.  At random it also disconnects and
reconnects, sends junk lines (each must get one error response), sends half a
request and closes, or sends an apply and closes without reading the answer.
The parent SIGKILLs random clients and starts them again, and watches the
server.

What it proves, checked at the end (exit 0 only when all hold):
  * the server never exited (0 exits) and still answers a ping;
  * every acknowledged (episode, stage) is in the database (read back with
    `sgdb sql --db DB`): an acknowledged stage is never lost;
  * no response was "internal" and no request went unanswered for 30 s;
  * some stages were acknowledged at all (the run did something).
It prints the server's RSS at 10 %, 50 % and the end of the run and its peak
(VmHWM from /proc/PID/status), to show that memory stays flat.
Standard library only.  The home scene is $SGDB_SOURCE_DIR/examples/data/home
or found from this file's path.
"""

import argparse
import collections
import json
import os
import random
import re
import shutil
import signal
import socket
import subprocess
import sys
import time

SOURCE_DIR = os.environ.get("SGDB_SOURCE_DIR") or os.path.dirname(
    os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HOME_SCENE = os.path.join(SOURCE_DIR, "examples", "data", "home", "scene.1.scene_graph.json")
READ_TIMEOUT = 30  # a request unanswered this long counts as a hang


# ---------------------------------------------------------------- client

def targets(scene_path):
    """(label, id) of every small or large object whose containers lead up to
    a room: the nodes a "move" may go to."""
    with open(scene_path) as f:
        g = json.load(f)
    by_id = {n["id"]: n for n in g["nodes"]}
    parent = {e["target"]: e["source"] for e in g["edges"] if e["type"] == "in"}
    out = []
    for n in g["nodes"]:
        if n["type"] not in ("small_object", "large_object"):
            continue
        cur, seen = n["id"], set()
        while cur in parent and cur not in seen:
            seen.add(cur)
            cur = parent[cur]
            if by_id.get(cur, {}).get("type") == "room":
                out.append((n["attributes"]["label"], n["id"], n["type"]))
                break
    return out


class Conn:
    def __init__(self, port):
        self.sock = socket.create_connection(("127.0.0.1", port), timeout=10)
        self.buf = b""

    def send(self, data):
        self.sock.settimeout(10)
        self.sock.sendall(data)

    def read(self):
        deadline = time.monotonic() + READ_TIMEOUT
        while b"\n" not in self.buf:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("no response in %d s" % READ_TIMEOUT)
            self.sock.settimeout(left)
            try:
                chunk = self.sock.recv(1 << 16)
            except socket.timeout:
                continue
            if not chunk:
                raise ConnectionError("server closed the connection")
            self.buf += chunk
        line, self.buf = self.buf.split(b"\n", 1)
        return json.loads(line)

    def ask(self, req):
        self.send((json.dumps(req) + "\n").encode())
        return self.read()

    def close(self):
        try:
            self.sock.close()
        except OSError:
            pass


JUNK = [b"not json", b"{", b"[]", b"null", b'{"op":"fly"}', b'{"op":"apply","episode":"x"}',
        b'{"op":"apply"}', b"\xff\xfe\xfd", b'{"op":"state","episode":1e999}',
        b'{"op":"ping","id":' + b"[" * 100 + b"]" * 100 + b"}"]  # over --max-depth 64


def client(port, scene, out_path, seed, deadline):
    rng = random.Random(seed)
    objs = targets(scene)
    large = [i for _, i, t in objs if t == "large_object"]
    out = open(out_path, "a")

    def note(line, sync=False):
        out.write(line + "\n")
        out.flush()
        if sync:
            os.fsync(out.fileno())

    def connect():
        t0 = time.monotonic()
        while True:
            try:
                return Conn(port)
            except OSError as e:
                if time.monotonic() - t0 > 10:
                    note("E connect %s" % e)
                    sys.exit(3)
                time.sleep(0.1)

    def answered(resp, what):
        if resp.get("ok") is not True:
            err = resp.get("error") or {}
            note("E %s %s: %s" % (err.get("code", "?").replace(" ", "_"), what,
                                  str(err.get("message"))[:200]))
            return False
        return True

    episode, last = None, -1
    while time.time() < deadline:
        c = connect()
        try:
            if episode is None or rng.random() < 0.3:
                r = c.ask({"op": "open_episode", "scene": "home", "near": rng.choice(large),
                           "instruction": "soak %d" % seed})
                if not answered(r, "open_episode"):
                    time.sleep(0.05)
                    continue
                episode, last = r["episode"], 0
                note("A %d 0" % episode, sync=True)
            for _ in range(rng.randint(5, 80)):
                if time.time() >= deadline:
                    break
                x = rng.random()
                if x < 0.03:  # junk: each line gets one error response
                    junk = rng.choice(JUNK + [b"#" + bytes(rng.randrange(256) for _ in range(30))
                                              .replace(b"\n", b"x")])
                    c.send(junk + b"\n")
                    r = c.read()
                    if r.get("ok") is not False:
                        note("E junk_accepted %r -> %s" % (junk[:40], json.dumps(r)[:200]))
                    elif r.get("error", {}).get("code") == "internal":
                        note("E internal junk %r: %s" % (junk[:40], r["error"].get("message")))
                    note("J")
                elif x < 0.05:  # half a line, then close
                    c.send(b'{"op":"apply","episode":%d,"subtask":"move' % episode)
                    note("H")
                    break
                elif x < 0.07:  # an apply whose answer is never read
                    label, node, _ = rng.choice(objs)
                    c.send((json.dumps({"op": "apply", "episode": episode,
                                        "subtask": "move %s %d" % (label, node)}) + "\n").encode())
                    note("X")
                    last = None  # unknown now whether it was written
                    break
                elif x < 0.10:  # a clean disconnect
                    note("R")
                    break
                elif x < 0.13:  # read your writes
                    r = c.ask({"op": "state", "episode": episode})
                    if answered(r, "state") and last is not None and r["latest"] < last:
                        note("E stale state latest %d < acknowledged %d" % (r["latest"], last))
                else:
                    label, node, _ = rng.choice(objs)
                    sub = "move %s %d" % (label, node)
                    r = c.ask({"op": "apply", "episode": episode, "subtask": sub})
                    if answered(r, "apply " + sub):
                        last = r["stage"]
                        note("A %d %d" % (episode, last), sync=True)
        except TimeoutError as e:
            note("E hang %s" % e)
        except (ConnectionError, OSError, ValueError) as e:
            note("D %s" % type(e).__name__)
        finally:
            c.close()
    out.close()
    return 0


# ---------------------------------------------------------------- parent

def mem_kb(pid, key):
    try:
        with open("/proc/%d/status" % pid) as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def mb(kb):
    return "?" if kb is None else "%.1f MB" % (kb / 1024.0)


def ping(port):
    try:
        c = Conn(port)
        try:
            return c.ask({"op": "ping"}).get("ok") is True
        finally:
            c.close()
    except (OSError, ValueError, TimeoutError):
        return False


def parent(a):
    sgdb, work = os.path.abspath(a.sgdb), os.path.abspath(a.workdir)
    shutil.rmtree(work, ignore_errors=True)
    acks_dir = os.path.join(work, "acks")
    os.makedirs(acks_dir)
    db = os.path.join(work, "soak.db")
    rng = random.Random(a.seed)
    r = subprocess.run([sgdb, "add-scene", "--db", db, "--name", "home", HOME_SCENE],
                       capture_output=True, timeout=60)
    if r.returncode != 0:
        print("FAIL setup: add-scene: %s" % r.stderr.decode(errors="replace").strip())
        return 1

    log_path = os.path.join(work, "serve.log")
    log = open(log_path, "wb")
    server = subprocess.Popen([sgdb, "serve", "--db", db, "--port", "0"],
                              stdin=subprocess.DEVNULL, stdout=log, stderr=log)
    port, t0 = None, time.monotonic()
    while port is None and time.monotonic() - t0 < 30 and server.poll() is None:
        m = re.search(rb"listening on \S+:(\d+)", open(log_path, "rb").read())
        port = int(m.group(1)) if m else None
        time.sleep(0.05)
    if port is None:
        server.kill()
        server.wait()
        print("FAIL setup: serve did not start: %s" % open(log_path, "rb").read().decode(
            errors="replace").strip()[-400:])
        return 1

    start = time.time()
    deadline = start + a.seconds
    clients, gen = {}, collections.Counter()
    early_exits = []

    def launch(i):
        gen[i] += 1
        path = os.path.join(acks_dir, "c%02d-%03d.txt" % (i, gen[i]))
        clients[i] = subprocess.Popen(
            [sys.executable, os.path.abspath(__file__), "--client", str(port), HOME_SCENE, path,
             str(rng.randrange(1 << 30)), repr(deadline)],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)

    try:
        for i in range(a.clients):
            launch(i)
        kills, samples, server_exit = 0, {}, None
        marks = {"10 %": start + 0.1 * a.seconds, "50 %": start + 0.5 * a.seconds}
        while time.time() < deadline:
            time.sleep(rng.uniform(0.2, 0.8))
            if server.poll() is not None:
                server_exit = server.returncode
                break
            for k, t in marks.items():
                if k not in samples and time.time() >= t:
                    samples[k] = mem_kb(server.pid, "VmRSS")
            for i, p in list(clients.items()):
                if p.poll() is not None:  # a client that ended by itself
                    if p.returncode != 0:
                        early_exits.append("client %d: exit %d: %s" % (
                            i, p.returncode, p.stderr.read().decode(errors="replace")[-300:]))
                    p.stderr.close()
                    if time.time() < deadline - 1:
                        launch(i)
            if rng.random() < 0.6 and time.time() < deadline - 1:
                i = rng.randrange(a.clients)
                p = clients[i]
                if p.poll() is None:
                    p.send_signal(signal.SIGKILL)
                    p.wait(timeout=10)
                    p.stderr.close()
                    kills += 1
                    launch(i)
        # The clients stop by themselves at the deadline.
        for i, p in clients.items():
            if p.stderr.closed:  # ended early, recorded above
                continue
            try:
                p.wait(timeout=max(1, deadline + READ_TIMEOUT + 5 - time.time()))
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)
                early_exits.append("client %d did not stop at the deadline (killed)" % i)
            else:
                if p.returncode != 0:
                    early_exits.append("client %d: exit %d: %s" % (
                        i, p.returncode, p.stderr.read().decode(errors="replace")[-300:]))
            p.stderr.close()
        if server_exit is None and server.poll() is not None:
            server_exit = server.returncode
        alive = server_exit is None and ping(port)
        samples["end"] = mem_kb(server.pid, "VmRSS")
        peak = mem_kb(server.pid, "VmHWM")

        # What the clients were told, and what the database holds.
        acked, counts, errors = set(), collections.Counter(), collections.Counter()
        examples = {}
        for name in sorted(os.listdir(acks_dir)):
            with open(os.path.join(acks_dir, name), errors="replace") as f:
                for line in f:
                    if not line.endswith("\n"):
                        continue  # cut short by SIGKILL
                    parts = line.split()
                    if not parts:
                        continue
                    counts[parts[0]] += 1
                    if parts[0] == "A" and len(parts) == 3:
                        acked.add((int(parts[1]), int(parts[2])))
                    elif parts[0] == "E":
                        key = parts[1] if len(parts) > 1 else "?"
                        errors[key] += 1
                        examples.setdefault(key, line.strip()[:240])
        rsql = subprocess.run([sgdb, "sql", "--db", db, "--mode", "csv", "--no-headers",
                               "SELECT episode_id, stage FROM stage"],
                              capture_output=True, timeout=120)
        stored = set()
        for line in rsql.stdout.decode(errors="replace").splitlines():
            m = re.match(r"^\s*(\d+)\s*,\s*(\d+)\s*$", line)
            if m:
                stored.add((int(m.group(1)), int(m.group(2))))
        lost = sorted(acked - stored)
    finally:
        for p in clients.values():
            if p.poll() is None:
                p.kill()
                p.wait(timeout=10)
        if server.poll() is None:
            server.send_signal(signal.SIGTERM)
            try:
                server.wait(timeout=10)
            except subprocess.TimeoutExpired:
                server.kill()
                server.wait(timeout=10)
        log.close()

    episodes = len({e for e, _ in acked})
    print("soak: %d clients, %d s: %d acknowledged stages in %d episodes; %d clients SIGKILLed; "
          "%d junk lines, %d half lines, %d unread answers, %d reconnects, %d dropped "
          "connections" % (a.clients, a.seconds, len(acked), episodes, kills, counts["J"],
                           counts["H"], counts["X"], counts["R"], counts["D"]))
    print("server: %s; RSS at 10 %% %s, at 50 %% %s, at the end %s; peak (VmHWM) %s" % (
        "alive" if alive else ("exited (%s)" % server_exit if server_exit is not None
                               else "not answering"),
        mb(samples.get("10 %")), mb(samples.get("50 %")), mb(samples.get("end")), mb(peak)))
    if errors:
        print("refusals seen by clients: %s" % ", ".join(
            "%s x%d (e.g. %s)" % (k, n, examples[k]) for k, n in errors.most_common()))
    for e in early_exits:
        print("note: %s" % e.strip())

    checks = [
        ("server alive, 0 exits", alive and server_exit is None,
         "server %s" % ("exit %s" % server_exit if server_exit is not None else "does not answer")),
        ("stages were acknowledged", len(acked) > 0, "no stage was acknowledged"),
        ("stages read back", rsql.returncode == 0 and stored,
         "sgdb sql: exit %d: %s" % (rsql.returncode, rsql.stderr.decode(errors="replace")[-300:])),
        ("0 lost acknowledged stages", not lost,
         "%d acknowledged stage(s) missing, e.g. %s" % (len(lost), lost[:5])),
        ("no internal errors", errors["internal"] == 0,
         "%d internal: %s" % (errors["internal"], examples.get("internal"))),
        ("no unanswered requests", errors["hang"] == 0,
         "%d requests unanswered for %d s" % (errors["hang"], READ_TIMEOUT)),
    ]
    failed = 0
    for name, ok, why in checks:
        print("%s %s%s" % ("PASS" if ok else "FAIL", name, "" if ok else ": " + why))
        failed += not ok
    return 1 if failed else 0


def main():
    if len(sys.argv) > 1 and sys.argv[1] == "--client":
        port, scene, out, seed, deadline = sys.argv[2:7]
        return client(int(port), scene, out, int(seed), float(deadline))
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("sgdb")
    ap.add_argument("workdir")
    ap.add_argument("--clients", type=int, default=8)
    ap.add_argument("--seconds", type=float, default=20)
    ap.add_argument("--seed", type=int, default=1)
    return parent(ap.parse_args())


if __name__ == "__main__":
    sys.exit(main())
