#!/usr/bin/env python3
"""Hostile clients against `sgdb serve` and the CLI edges (issue 20).

    python3 hostile_test.py SGDB_BINARY WORKDIR [-k SUBSTRING ...]

Each case feeds sgdb one of the inputs a broken or malicious client (or
dataset) can send and checks the real behaviour: a typed refusal (the
response's error code, the CLI's exit status 2 and message), within a time
bound, with the server still alive and answering afterwards and the database
unchanged.  One line per case, `PASS name: detail`, `FAIL name: detail` or
`SKIP name: reason`; exit 0 when no case failed, 1 otherwise.

What the cases prove:
  a. deep JSON nesting (a 50,000-deep `id`, a 200,000-deep junk field) is
     refused as "too large" (over --max-depth, default 64) instead of
     overflowing the stack; stdio and TCP; the session goes on.
  b. a line over --max-line-bytes is refused as "too large" quickly and the
     same connection (or stdin) still works.
  c. a client that closes before reading its (large) answer does not kill
     the server (SIGPIPE): it stays up and accepts new connections.
  d. runaway SQL stops at --time-budget-ms ("timeout") and is cancelled when
     its client goes away (the server's CPU time stops growing).
  e. read-only SQL (serve "sql" and `sgdb sql` without --write) refuses
     ATTACH, transactions, safety PRAGMAs, fts3_tokenizer, load_extension and
     every write, and still allows ordinary reads; `--write` writes.
  f. results are capped (--max-rows, --max-result-bytes, the request's
     "max_rows"): "too large" naming the cap, never "internal".
  g. episode ids beyond int64 are "invalid argument" naming the number sent.
  h. subtasks: bad finish arguments, "-0" as a node id, a containment cycle
     even with --unchecked, and an empty observed scene graph are refused and
     write nothing.
  i. import reads regular files only (FIFO, /dev/zero), within --max-file-mb,
     bounds --threads, and refuses subtasks after finish and label/node
     mismatches, leaving the database without scenes.
  j. a writer waits for another writer's lock instead of failing at once.
  k. plan_step on a 20,000-node scene is refused ("too large") in under 1 s.

Every wait is bounded (socket and subprocess timeouts; processes are killed
on timeout or at the end of their case), so a hang is a FAIL, not a hung test.
Standard library only.  The source tree is $SGDB_SOURCE_DIR or derived from
this file's path; grid-mini is $SGDB_GRID_MINI or ../shared/datasets/grid-mini
beside the source tree.
"""

import json
import os
import re
import shutil
import signal
import socket
import sqlite3
import subprocess
import sys
import threading
import time
import traceback

SOURCE_DIR = os.environ.get("SGDB_SOURCE_DIR") or os.path.dirname(
    os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HOME_SCENE = os.path.join(SOURCE_DIR, "examples", "data", "home", "scene.1.scene_graph.json")
GRID_MINI = os.environ.get("SGDB_GRID_MINI") or os.path.join(
    os.path.dirname(SOURCE_DIR), "shared", "datasets", "grid-mini")
MODEL = os.path.join(SOURCE_DIR, "planner", "models", "grid-default.pt")

MAX_RESPONSE = 64 << 20  # a response line longer than this is a failure, not read on
CASE_LIMIT_S = 120       # the watchdog kills a case's processes after this


class Failure(Exception):
    pass


class Skip(Exception):
    pass


def check(cond, detail):
    if not cond:
        raise Failure(detail)


def describe_rc(rc):
    if rc is None:
        return "still running"
    if rc < 0:
        try:
            return "killed by %s" % signal.Signals(-rc).name
        except ValueError:
            return "killed by signal %d" % -rc
    return "exit %d" % rc


def short(text, n=300):
    if isinstance(text, bytes):
        text = text.decode("utf-8", "replace")
    text = text.strip().replace("\n", " | ")
    return text if len(text) <= n else text[:n] + "..."


# ---------------------------------------------------------------- processes

class Ctx:
    """Per-case state: a scratch directory and the processes to clean up."""

    def __init__(self, sgdb, workdir, name):
        self.sgdb = sgdb
        self.dir = os.path.join(workdir, re.sub(r"[^A-Za-z0-9_.-]", "_", name))
        shutil.rmtree(self.dir, ignore_errors=True)
        os.makedirs(self.dir)
        self.procs = []
        self.lock = threading.Lock()

    def path(self, *parts):
        return os.path.join(self.dir, *parts)

    def track(self, p):
        with self.lock:
            self.procs.append(p)
        return p

    def cleanup(self):
        with self.lock:
            procs, self.procs = self.procs, []
        for p in procs:
            if p.poll() is None:
                try:
                    p.kill()
                except OSError:
                    pass
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                pass
            for f in (p.stdin, p.stdout, p.stderr):
                try:
                    if f:
                        f.close()
                except OSError:
                    pass

    # -- one-shot CLI runs --------------------------------------------------
    def cli(self, args, timeout=60, stdin_data=None):
        """Runs sgdb ARGS; returns (rc, stdout, stderr, seconds).  rc is None
        when it ran past `timeout` (it is then killed)."""
        t0 = time.monotonic()
        p = self.track(subprocess.Popen([self.sgdb] + list(args), stdin=subprocess.PIPE,
                                        stdout=subprocess.PIPE, stderr=subprocess.PIPE))
        try:
            out, err = p.communicate(stdin_data, timeout=timeout)
            rc = p.returncode
        except subprocess.TimeoutExpired:
            p.kill()
            out, err = p.communicate(timeout=10)
            rc = None
        return rc, out.decode("utf-8", "replace"), err.decode("utf-8", "replace"), \
            time.monotonic() - t0

    def cli_ok(self, args, what, timeout=120):
        rc, out, err, _ = self.cli(args, timeout)
        check(rc == 0, "setup: %s: %s: %s" % (what, describe_rc(rc), short(err or out)))
        return out

    # -- databases ----------------------------------------------------------
    def home_db(self, name="h.db", episode=True):
        """A database with the home scene (as 'home') and, optionally, episode 1
        near the sofa (node 20)."""
        db = self.path(name)
        self.cli_ok(["add-scene", "--db", db, "--name", "home", HOME_SCENE], "add-scene")
        if episode:
            out = self.cli_ok(["new-episode", "--db", db, "--scene", "home", "--near", "20",
                               "--instruction", "hostile test"], "new-episode")
            check(out.strip().isdigit(), "setup: new-episode printed %r" % out)
        return db

    # -- servers ------------------------------------------------------------
    def serve_tcp(self, db, *flags):
        return TcpServer(self, db, list(flags))

    def serve_stdio(self, db, *flags):
        return StdioServer(self, db, list(flags))


def sql_ro(db, query, params=()):
    """The test's own read of a database (Python's sqlite3, read-only)."""
    con = sqlite3.connect("file:%s?mode=ro" % db, uri=True, timeout=10)
    try:
        return con.execute(query, params).fetchall()
    finally:
        con.close()


def latest_stage(db, episode=1):
    return sql_ro(db, "SELECT max(stage) FROM stage WHERE episode_id = ?", (episode,))[0][0]


def episode_finished(db, episode=1):
    return sql_ro(db, "SELECT finished FROM episode WHERE episode_id = ?", (episode,))[0][0]


def cpu_seconds(pid):
    with open("/proc/%d/stat" % pid) as f:
        fields = f.read().rsplit(")", 1)[1].split()
    # after the comm: state is field 3, utime 14, stime 15 (1-based in proc(5))
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class StderrCollector(threading.Thread):
    def __init__(self, stream):
        super().__init__(daemon=True)
        self.stream, self.lines, self.cv = stream, [], threading.Condition()

    def run(self):
        for raw in iter(self.stream.readline, b""):
            with self.cv:
                self.lines.append(raw.decode("utf-8", "replace").rstrip("\n"))
                self.cv.notify_all()
        with self.cv:
            self.lines.append(None)  # EOF
            self.cv.notify_all()

    def text(self):
        with self.cv:
            return "\n".join(l for l in self.lines if l is not None)

    def wait_for(self, pattern, timeout):
        deadline = time.monotonic() + timeout
        with self.cv:
            i = 0
            while True:
                while i < len(self.lines):
                    line = self.lines[i]
                    i += 1
                    if line is None:
                        return None
                    m = re.search(pattern, line)
                    if m:
                        return m
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self.cv.wait(left)


class Server:
    def alive(self):
        return self.proc.poll() is None

    def status(self):
        return "server %s" % describe_rc(self.proc.poll())

    def check_alive(self, when):
        if not self.alive():
            time.sleep(0.1)
            raise Failure("%s: %s; stderr: %s" % (when, self.status(), short(self.err.text(), 400)))

    def stop(self):
        if self.alive():
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)


class TcpServer(Server):
    """`sgdb serve --db DB --port 0 FLAGS`, its port read from stderr."""

    def __init__(self, ctx, db, flags):
        self.ctx = ctx
        self.proc = ctx.track(subprocess.Popen(
            [ctx.sgdb, "serve", "--db", db, "--port", "0"] + flags,
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE))
        self.err = StderrCollector(self.proc.stderr)
        self.err.start()
        m = self.err.wait_for(r"listening on (\S+):(\d+)", 30)
        if not m:
            try:
                self.proc.wait(timeout=2)
            except subprocess.TimeoutExpired:
                pass
            raise Failure("serve %s did not start: %s; stderr: %s" %
                          (" ".join(flags), self.status(), short(self.err.text(), 400)))
        self.port = int(m.group(2))

    def connect(self, timeout=10):
        return Client(socket.create_connection(("127.0.0.1", self.port), timeout=timeout), self)


class Client:
    """One TCP connection: send lines, read response lines with deadlines."""

    def __init__(self, sock, server):
        self.sock, self.server, self.buf = sock, server, b""

    def send(self, data):
        if isinstance(data, (dict, list)):
            data = json.dumps(data)
        if isinstance(data, str):
            data = data.encode()
        if not data.endswith(b"\n"):
            data += b"\n"
        self.sock.settimeout(30)
        self.sock.sendall(data)

    def read(self, timeout=10):
        """The next response (parsed), or Failure on timeout, EOF or junk."""
        deadline = time.monotonic() + timeout
        while b"\n" not in self.buf:
            if len(self.buf) > MAX_RESPONSE:
                raise Failure("a response line over %d MiB" % (MAX_RESPONSE >> 20))
            left = deadline - time.monotonic()
            if left <= 0:
                raise Failure("no response within %.1f s (%s)" % (timeout, self.server.status()))
            self.sock.settimeout(left)
            try:
                chunk = self.sock.recv(1 << 20)
            except socket.timeout:
                continue
            except OSError as e:
                raise Failure("connection error (%s) (%s)" % (e, self.server.status()))
            if not chunk:
                time.sleep(0.2)
                raise Failure("connection closed without a response (%s)" % self.server.status())
            self.buf += chunk
        line, self.buf = self.buf.split(b"\n", 1)
        try:
            return json.loads(line)
        except ValueError:
            raise Failure("response is not JSON: %s" % short(line))

    def ask(self, req, timeout=10):
        self.send(req)
        return self.read(timeout)

    def close(self):
        try:
            self.sock.close()
        except OSError:
            pass


class StdioServer(Server):
    """`sgdb serve --db DB --stdio FLAGS`; writes and reads in threads."""

    def __init__(self, ctx, db, flags):
        self.proc = ctx.track(subprocess.Popen(
            [ctx.sgdb, "serve", "--db", db, "--stdio"] + flags,
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE))
        self.err = StderrCollector(self.proc.stderr)
        self.err.start()
        self.lines, self.cv = [], threading.Condition()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        fd, buf, overlong = self.proc.stdout.fileno(), b"", False
        while True:
            try:
                chunk = os.read(fd, 1 << 20)
            except OSError:
                chunk = b""
            if not chunk:
                break
            buf += chunk
            while b"\n" in buf:
                line, buf = buf.split(b"\n", 1)
                with self.cv:
                    self.lines.append(Failure("a response line over %d MiB" % (MAX_RESPONSE >> 20))
                                      if overlong else line)
                    self.cv.notify_all()
                overlong = False
            if len(buf) > MAX_RESPONSE:
                buf, overlong = b"", True
        with self.cv:
            self.lines.append(None)
            self.cv.notify_all()

    def send(self, data):
        if isinstance(data, (dict, list)):
            data = json.dumps(data)
        if isinstance(data, str):
            data = data.encode()
        if not data.endswith(b"\n"):
            data += b"\n"

        def write():
            try:
                self.proc.stdin.write(data)
                self.proc.stdin.flush()
            except (BrokenPipeError, OSError, ValueError):
                pass
        t = threading.Thread(target=write, daemon=True)
        t.start()
        return t

    def read(self, timeout=10):
        deadline = time.monotonic() + timeout
        with self.cv:
            while not self.lines:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise Failure("no response within %.1f s (%s)" % (timeout, self.status()))
                self.cv.wait(left)
            line = self.lines[0]
            if line is None:
                time.sleep(0.2)
                raise Failure("stdout closed without a response (%s; stderr: %s)" %
                              (self.status(), short(self.err.text())))
            self.lines.pop(0)
        if isinstance(line, Failure):
            raise line
        try:
            return json.loads(line)
        except ValueError:
            raise Failure("response is not JSON: %s" % short(line))

    def ask(self, req, timeout=10):
        self.send(req)
        return self.read(timeout)


def expect_error(resp, code, what, id_null=False):
    err = resp.get("error") if isinstance(resp, dict) else None
    check(isinstance(err, dict) and resp.get("ok") is False,
          "%s: expected error %r, got %s" % (what, code, short(json.dumps(resp))))
    check(err.get("code") == code, "%s: expected code %r, got %r: %s" %
          (what, code, err.get("code"), short(str(err.get("message")))))
    if id_null:
        check("id" in resp and resp["id"] is None, "%s: id should be null, got %s" %
              (what, short(json.dumps(resp.get("id")))))
    return err.get("message") or ""


def expect_ok(resp, what):
    check(isinstance(resp, dict) and resp.get("ok") is True,
          "%s: expected ok, got %s" % (what, short(json.dumps(resp))))
    return resp


def ping_ok(server_or_client, what="ping afterwards"):
    return expect_ok(server_or_client.ask({"id": "after", "op": "ping"}), what)


def deep(n):
    return "[" * n + "]" * n


# ---------------------------------------------------------------- cases

CASES = []


def case(name):
    def reg(fn):
        CASES.append((name, fn))
        return fn
    return reg


# a. deep nesting -------------------------------------------------------------

DEEP_ID_PING = '{"op":"ping","id":' + deep(50000) + "}"


@case("a.deep_id_stdio")
def _(c):
    s = c.serve_stdio(c.home_db(episode=False))
    expect_error(s.ask(DEEP_ID_PING, 15), "too large", "50,000-deep id", id_null=True)
    ping_ok(s)
    return "refused as too large (id null), next ping answered"


@case("a.deep_id_tcp")
def _(c):
    s = c.serve_tcp(c.home_db(episode=False))
    cl = s.connect()
    expect_error(cl.ask(DEEP_ID_PING, 15), "too large", "50,000-deep id", id_null=True)
    ping_ok(cl, "ping on the same connection")
    ping_ok(s.connect(), "ping on a new connection")
    s.check_alive("after the deep id")
    return "refused as too large (id null), same and new connection answer"


@case("a.deep_observe_tcp")
def _(c):
    s = c.serve_tcp(c.home_db())
    cl = s.connect()
    line = '{"id":7,"op":"observe","episode":1,"junk":' + deep(200000) + "}"
    msg = expect_error(cl.ask(line, 15), "too large", "observe with a 200,000-deep field")
    ping_ok(cl, "ping on the same connection")
    s.check_alive("after the deep observe")
    return "too large: %s" % short(msg, 120)


@case("a.deep_observe_stdio")
def _(c):
    s = c.serve_stdio(c.home_db())
    line = '{"id":7,"op":"observe","episode":1,"junk":' + deep(200000) + "}"
    expect_error(s.ask(line, 15), "too large", "observe with a 200,000-deep field")
    ping_ok(s)
    return "too large, next ping answered"


@case("a.max_depth_flag")
def _(c):
    db = c.home_db(episode=False)
    s = c.serve_stdio(db)  # default 64
    r = expect_ok(s.ask('{"op":"ping","id":' + deep(20) + "}"), "20-deep id, default limit")
    check(r.get("id") == json.loads(deep(20)), "20-deep id not echoed back intact")
    expect_error(s.ask('{"op":"ping","id":' + deep(100) + "}"), "too large",
                 "100-deep id, default limit (64)")
    s2 = c.serve_stdio(db, "--max-depth", "8")
    expect_ok(s2.ask('{"op":"ping","id":' + deep(3) + "}"), "3-deep id, --max-depth 8")
    expect_error(s2.ask('{"op":"ping","id":' + deep(16) + "}"), "too large",
                 "16-deep id, --max-depth 8")
    return "default: 20 deep ok, 100 refused; --max-depth 8: 3 ok, 16 refused"


# b. line limit ---------------------------------------------------------------

BIG_LINE = b'{"op":"ping","id":1,"pad":"' + b"x" * (5 << 20) + b'"}\n'


@case("b.long_line_tcp")
def _(c):
    s = c.serve_tcp(c.home_db(episode=False), "--max-line-bytes", "1048576")
    cl = s.connect()
    errors = []

    def push():
        try:
            cl.sock.sendall(BIG_LINE)
        except OSError as e:
            errors.append(e)
    t0 = time.monotonic()
    t = threading.Thread(target=push, daemon=True)
    t.start()
    msg = expect_error(cl.read(10), "too large", "a 5 MB line with --max-line-bytes 1048576")
    took = time.monotonic() - t0
    t.join(10)
    check(not t.is_alive(), "the server stopped reading the rest of the 5 MB line")
    check(not errors, "sending the 5 MB line failed: %s (%s)" % (errors and errors[0], s.status()))
    check(took < 5, "refusal took %.1f s" % took)
    ping_ok(cl, "ping on the same connection")
    s.check_alive("after the long line")
    return "too large in %.2f s, same connection answers (%s)" % (took, short(msg, 100))


@case("b.long_line_stdio")
def _(c):
    s = c.serve_stdio(c.home_db(episode=False), "--max-line-bytes", "1048576")
    t0 = time.monotonic()
    s.send(BIG_LINE)
    expect_error(s.read(10), "too large", "a 5 MB line with --max-line-bytes 1048576")
    took = time.monotonic() - t0
    check(took < 5, "refusal took %.1f s" % took)
    ping_ok(s)
    return "too large in %.2f s, next ping answered" % took


# c. disconnect ---------------------------------------------------------------

BIG_ANSWER_SQL = ("WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x+1 FROM c WHERE x < 90000) "
                  "SELECT x, printf('%080d', x) AS pad FROM c")


@case("c.disconnect_big_answer")
def _(c):
    s = c.serve_tcp(c.home_db(episode=False))
    for i in range(3):
        cl = s.connect()
        cl.send({"id": i, "op": "sql", "query": BIG_ANSWER_SQL})
        cl.close()
        time.sleep(1.0)
        s.check_alive("after client %d closed before its 90,000-row answer" % (i + 1))
    ping_ok(s.connect(), "ping on a new connection")
    # The answer is within the limits: a client that reads gets all of it.
    r = expect_ok(s.connect().ask({"op": "sql", "query": BIG_ANSWER_SQL}, 60),
                  "the 90,000-row answer read in full")
    check(len(r.get("rows", [])) == 90000, "expected 90000 rows, got %d" % len(r.get("rows", [])))
    s.check_alive("at the end")
    return "alive after 3 early closes; a reader gets all 90,000 rows"


@case("c.disconnect_plan_step")
def _(c):
    s = c.serve_tcp(c.home_db())
    for i in range(3):
        cl = s.connect()
        cl.send(b'{"id":1,"op":"plan_step","episode":1}\n{"id":2,"op":"ping"}\n')
        cl.close()
        # Another client's plan_step is answered once the planner is loaded (or
        # refused at once in a build without it); any answer will do.
        s.connect().ask({"op": "plan_step", "episode": 1}, 60)
        time.sleep(1.0)
        s.check_alive("after client %d sent plan_step + ping and closed" % (i + 1))
    ping_ok(s.connect(), "ping on a new connection")
    return "alive after 3 clients closed without reading"


# d. runaway SQL --------------------------------------------------------------

RUNAWAY = "WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x+1 FROM c) SELECT count(*) FROM c"


@case("d.runaway_timeout")
def _(c):
    s = c.serve_tcp(c.home_db(episode=False), "--time-budget-ms", "500")
    cl = s.connect()
    t0 = time.monotonic()
    msg = expect_error(cl.ask({"op": "sql", "query": RUNAWAY}, 10), "timeout",
                       "unbounded recursive CTE with --time-budget-ms 500")
    took = time.monotonic() - t0
    check(took < 5, "timeout answered after %.1f s" % took)
    ping_ok(cl, "ping on the same connection")
    return "timeout in %.2f s (%s)" % (took, short(msg, 100))


@case("d.runaway_cancelled_on_disconnect")
def _(c):
    s = c.serve_tcp(c.home_db(episode=False), "--time-budget-ms", "60000")
    pid = s.proc.pid
    cpu0 = cpu_seconds(pid)
    cl = s.connect()
    cl.send({"op": "sql", "query": RUNAWAY})
    time.sleep(0.5)
    cl.close()
    busy = cpu_seconds(pid) - cpu0
    check(busy > 0.1, "setup: the query used only %.2f s of CPU in 0.5 s" % busy)
    time.sleep(2.0)
    s.check_alive("2 s after the client went away")
    a = cpu_seconds(pid)
    time.sleep(1.0)
    grew = cpu_seconds(pid) - a
    check(grew < 0.15, "the server still burns CPU 2 s after the client left: "
          "%.2f s of CPU in the next 1 s" % grew)
    ping_ok(s.connect(), "ping on a new connection")
    return "CPU stopped (%.2f s in the 3rd second after close)" % grew


# e. read-only SQL ------------------------------------------------------------

def other_sqlite(c):
    p = c.path("other.sqlite")
    con = sqlite3.connect(p)
    con.execute("CREATE TABLE secret(v TEXT)")
    con.execute("INSERT INTO secret VALUES ('top-secret-value')")
    con.commit()
    con.close()
    return p


def refused_statements(other):
    return [
        "ATTACH DATABASE '%s' AS x" % other,
        "BEGIN",
        "BEGIN IMMEDIATE",
        "SAVEPOINT a",
        "PRAGMA writable_schema=ON",
        "PRAGMA query_only=0",
        "PRAGMA foreign_keys=OFF",
        "PRAGMA journal_mode=DELETE",
        "SELECT fts3_tokenizer('simple')",
        "SELECT load_extension('x')",
        "INSERT INTO meta(key, value) VALUES ('evil', '1')",
        "UPDATE episode SET instruction = 'evil'",
        "DELETE FROM stage",
        "CREATE TABLE evil(x)",
        "CREATE TEMP TABLE evil(x)",
        "DROP TABLE stage",
    ]


def allowed_statements(db):
    views = [r[0] for r in sql_ro(db, "SELECT name FROM sqlite_master WHERE type='view'")]
    return ["SELECT * FROM stage",
            "SELECT * FROM scene_at(1, 0)",
            "SELECT * FROM sqlite_master",
            "PRAGMA table_info(stage)",
            "SELECT name FROM sqlite_master WHERE type='view'"] + \
        ["SELECT count(*) FROM %s" % v for v in views if v.startswith("v_")]


def fingerprint(db):
    """What a refused statement must not change."""
    return (sql_ro(db, "SELECT type, name, sql FROM sqlite_master ORDER BY name"),
            sql_ro(db, "SELECT * FROM meta ORDER BY key"),
            sql_ro(db, "SELECT count(*) FROM stage"),
            sql_ro(db, "SELECT instruction FROM episode ORDER BY episode_id"),
            sql_ro(db, "PRAGMA journal_mode"))


@case("e.serve_refuses")
def _(c):
    db = c.home_db()
    other = other_sqlite(c)
    before = fingerprint(db)
    s = c.serve_stdio(db)
    bad = []
    for q in refused_statements(other):
        r = s.ask({"op": "sql", "query": q}, 15)
        code = (r.get("error") or {}).get("code") if r.get("ok") is False else "ok"
        if code != "read-only":
            bad.append("%s -> %s" % (q, code))
    # Whatever ATTACH did, the other file must not be readable.
    r = s.ask({"op": "sql", "query": "SELECT * FROM x.secret"}, 15)
    if r.get("ok") or "top-secret-value" in json.dumps(r):
        bad.append("SELECT * FROM x.secret after ATTACH -> read the other database")
    ping_ok(s)
    s.stop()
    check(fingerprint(db) == before, "the database changed")
    check(not bad, "not refused as read-only: " + "; ".join(bad))
    return "%d statements refused as read-only, database unchanged" % len(refused_statements(other))


@case("e.serve_allows")
def _(c):
    db = c.home_db()
    s = c.serve_stdio(db)
    bad = []
    for q in allowed_statements(db):
        r = s.ask({"op": "sql", "query": q}, 15)
        if r.get("ok") is not True:
            bad.append("%s -> %s" % (q, short(json.dumps(r.get("error")), 120)))
    check(not bad, "refused: " + "; ".join(bad))
    return "%d reads allowed" % len(allowed_statements(db))


@case("e.cli_refuses")
def _(c):
    db = c.home_db()
    other = other_sqlite(c)
    before = fingerprint(db)
    bad = []
    for q in refused_statements(other):
        rc, out, err, _ = c.cli(["sql", "--db", db, q], 30)
        if rc != 2 or not err.strip():
            bad.append("%s -> %s%s" % (q, describe_rc(rc), "" if err.strip() else " (no message)"))
    rc, out, err, _ = c.cli(["sql", "--db", db, "ATTACH DATABASE '%s' AS x" % other,
                             "SELECT * FROM x.secret"], 30)
    if "top-secret-value" in out:
        bad.append("ATTACH + SELECT * FROM x.secret printed the other database's row")
    check(fingerprint(db) == before, "the database changed: " + "; ".join(bad))
    check(not bad, "not refused with exit 2: " + "; ".join(bad))
    return "%d statements refused (exit 2, a message), database unchanged" % \
        len(refused_statements(other))


@case("e.cli_allows")
def _(c):
    db = c.home_db()
    bad = []
    for q in allowed_statements(db):
        rc, out, err, _ = c.cli(["sql", "--db", db, "--mode", "csv", q], 30)
        if rc != 0:
            bad.append("%s -> %s: %s" % (q, describe_rc(rc), short(err, 120)))
    check(not bad, "refused: " + "; ".join(bad))
    return "%d reads allowed" % len(allowed_statements(db))


@case("e.cli_write")
def _(c):
    db = c.home_db()
    rc, out, err, _ = c.cli(["sql", "--write", "--db", db,
                             "INSERT INTO meta(key, value) VALUES ('hostile_test', 'written')"], 30)
    check(rc == 0, "sql --write INSERT: %s: %s" % (describe_rc(rc), short(err)))
    rows = sql_ro(db, "SELECT value FROM meta WHERE key = 'hostile_test'")
    check(rows == [("written",)], "the INSERT did not land: %r" % rows)
    return "sql --write INSERT works"


# f. result caps --------------------------------------------------------------

def rows_sql(n, limit=None):
    return ("WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x+1 FROM c WHERE x < %d) "
            "SELECT x FROM c" % n)


@case("f.zeroblob")
def _(c):
    s = c.serve_tcp(c.home_db(episode=False))
    cl = s.connect()
    t0 = time.monotonic()
    msg = expect_error(cl.ask({"op": "sql", "query": "SELECT zeroblob(500000000)"}, 30),
                       "too large", "SELECT zeroblob(500000000)")
    ping_ok(cl, "ping on the same connection")
    return "too large in %.2f s (%s)" % (time.monotonic() - t0, short(msg, 100))


@case("f.rows_30m")
def _(c):
    s = c.serve_tcp(c.home_db(episode=False))
    cl = s.connect()
    t0 = time.monotonic()
    q = ("WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x+1 FROM c) "
         "SELECT x FROM c WHERE x < 30000000")
    msg = expect_error(cl.ask({"op": "sql", "query": q}, 30), "too large", "a 30M-row select")
    check(any(w in msg for w in ("100000", "max_rows", "max-rows")),
          "the message does not name the cap: %s" % short(msg))
    ping_ok(cl, "ping on the same connection")
    return "too large in %.2f s: %s" % (time.monotonic() - t0, short(msg, 100))


@case("f.max_rows_flag")
def _(c):
    s = c.serve_stdio(c.home_db(episode=False), "--max-rows", "10")
    r = expect_ok(s.ask({"op": "sql", "query": rows_sql(10)}), "10 rows with --max-rows 10")
    check(len(r["rows"]) == 10, "expected 10 rows, got %d" % len(r["rows"]))
    msg = expect_error(s.ask({"op": "sql", "query": rows_sql(11)}), "too large",
                       "11 rows with --max-rows 10")
    check("10" in msg, "the message does not name the cap (10): %s" % short(msg))
    expect_error(s.ask({"op": "sql", "query": rows_sql(20), "max_rows": 1000}), "too large",
                 "20 rows with --max-rows 10 and max_rows 1000 (a request cannot raise the cap)")
    return "10 rows ok, 11 refused, a request's max_rows cannot raise it"


@case("f.max_rows_field")
def _(c):
    s = c.serve_stdio(c.home_db(episode=False))
    r = expect_ok(s.ask({"op": "sql", "query": rows_sql(3), "max_rows": 3}), "3 rows, max_rows 3")
    check(len(r["rows"]) == 3, "expected 3 rows, got %d" % len(r["rows"]))
    expect_error(s.ask({"op": "sql", "query": rows_sql(5), "max_rows": 3}), "too large",
                 "5 rows with max_rows 3")
    expect_ok(s.ask({"op": "sql", "query": rows_sql(5)}), "the next request has the default cap")
    return "max_rows lowers the cap for its request"


@case("f.max_result_bytes_flag")
def _(c):
    s = c.serve_stdio(c.home_db(episode=False), "--max-result-bytes", "4096")
    expect_ok(s.ask({"op": "sql", "query": "SELECT printf('%0100d', 1)"}), "100 bytes")
    expect_error(s.ask({"op": "sql", "query": "SELECT hex(zeroblob(4000))"}), "too large",
                 "one 8,000-byte value with --max-result-bytes 4096")
    expect_error(s.ask({"op": "sql", "query": "SELECT printf('%0100d', x) FROM (" +
                        rows_sql(100) + ")"}), "too large",
                 "100 rows of 100 bytes with --max-result-bytes 4096")
    return "100 bytes ok; 8,000 bytes and 10,000 bytes over rows refused"


# g. ids beyond int64 ---------------------------------------------------------

def big_episode(c, text):
    s = c.serve_stdio(c.home_db())
    msg = expect_error(s.ask('{"id":1,"op":"state","episode":%s}' % text), "invalid argument",
                       "state of episode %s" % text)
    check(text in msg, "the message does not name %s: %s" % (text, short(msg)))
    check(not re.search(r"-\d", msg), "the message shows a wrapped number: %s" % short(msg))
    msg2 = expect_error(s.ask('{"id":2,"op":"apply","episode":%s,"subtask":"move sofa 20"}' % text),
                        "invalid argument", "apply to episode %s" % text)
    check(text in msg2, "apply: the message does not name %s: %s" % (text, short(msg2)))
    return "invalid argument: %s" % short(msg, 100)


@case("g.episode_2_63")
def _(c):
    return big_episode(c, "9223372036854775808")


@case("g.episode_2_64_minus_1")
def _(c):
    return big_episode(c, "18446744073709551615")


@case("g.cli_episode_past_int64")
def _(c):
    """The CLI names an integer past int64 as sent, not the nearest int64."""
    db = c.home_db()
    for big in ("9223372036854775808", "18446744073709551615"):
        rc, out, err, _ = c.cli(["show", "--db", db, "--episode", big, "--stage", "0"], 30)
        check(rc != 0, "show --episode %s: exit 0" % big)
        check(big in err and "out of range" in err,
              "show --episode %s: the message does not name the number: %s" % (big, short(err)))
    return "refused, naming the number: %s" % short(err, 100)


# h. subtasks -----------------------------------------------------------------

def refused_apply(c, args, words=(), what=None):
    db = c.home_db()
    before = (latest_stage(db), episode_finished(db))
    rc, out, err, _ = c.cli(["apply", "--db", db, "--episode", "1"] + args, 30)
    what = what or "apply %s" % " ".join(args)
    after = (latest_stage(db), episode_finished(db))
    check(rc == 2, "%s: %s (expected exit 2): %s" % (what, describe_rc(rc), short(err or out)))
    for w in words:
        check(w in err, "%s: the message does not mention %r: %s" % (what, w, short(err)))
    check(after == before, "%s: the episode changed: (latest, finished) %s -> %s" %
          (what, before, after))
    return "exit 2: %s" % short(err, 120)


@case("h.finish_floor_1")
def _(c):
    return refused_apply(c, ["finish floor 1"])


@case("h.finish_banana_999")
def _(c):
    return refused_apply(c, ["finish banana 999"])


@case("h.move_minus_zero")
def _(c):
    return refused_apply(c, ["move teacup -0"], words=("bad input",))


@case("h.unchecked_cycle")
def _(c):
    return refused_apply(c, ["--unchecked", "pick floor 0"], words=("cycle",))


@case("h.observe_empty_scene")
def _(c):
    db = c.home_db()
    s = c.serve_stdio(db)
    before = expect_ok(s.ask({"op": "state", "episode": 1}), "state before")
    msg = expect_error(s.ask({"op": "observe", "episode": 1,
                              "scene_graph": {"nodes": [], "edges": []}}),
                       "bad input", "observe of an empty scene graph")
    after = expect_ok(s.ask({"op": "state", "episode": 1}), "state after")
    check(after["latest"] == before["latest"],
          "latest stage %s -> %s" % (before["latest"], after["latest"]))
    check(after["scene_graph"] == before["scene_graph"], "the latest scene graph changed")
    return "bad input, latest stage unchanged (%s)" % short(msg, 100)


# i. import -------------------------------------------------------------------

def grid_dataset(c, name="data", tasks=(0, 1)):
    """A small GRID-layout copy of grid-mini: its blueprint, tasks `tasks`
    and their stage files."""
    if not os.path.isfile(os.path.join(GRID_MINI, "scene.2.instr.json")):
        raise Skip("grid-mini not found at %s (set SGDB_GRID_MINI)" % GRID_MINI)
    d = c.path(name)
    g = os.path.join(d, "scene.2.graphs")
    os.makedirs(g)
    shutil.copy(os.path.join(GRID_MINI, "scene.2.scene_graph.json"), d)
    with open(os.path.join(GRID_MINI, "scene.2.instr.json")) as f:
        cmds = [t for t in json.load(f)["commands"] if t["id"] in tasks]
    for t in cmds:
        for s in range(len(t["low"])):
            for kind in ("rg", "sg"):
                fn = "scene.2.instr.%d.%s.%d.json" % (t["id"], kind, s)
                shutil.copy(os.path.join(GRID_MINI, "scene.2.graphs", fn), g)
    write_tasks(d, cmds)
    return d, cmds


def write_tasks(d, cmds):
    with open(os.path.join(d, "scene.2.instr.json"), "w") as f:
        json.dump({"commands": cmds}, f, indent=4)


def stage_file(d, task, kind, stage):
    return os.path.join(d, "scene.2.graphs", "scene.2.instr.%d.%s.%d.json" % (task, kind, stage))


def scene_count(db):
    if not os.path.exists(db):
        return 0
    try:
        return sql_ro(db, "SELECT count(*) FROM scene")[0][0]
    except sqlite3.Error:
        return 0  # no schema: nothing was imported


def refused_import(c, d, extra=(), words=(), timeout=10, db_name="i.db"):
    db = c.path(db_name)
    rc, out, err, took = c.cli(["import", "--db", db] + list(extra) + [d], timeout)
    check(rc is not None, "import still running after %d s (killed)" % timeout)
    check(rc == 2, "import: %s (expected exit 2): %s" % (describe_rc(rc), short(err or out)))
    low = err.lower()
    check(any(w.lower() in low for w in words) if words else err.strip(),
          "the message mentions none of %s: %s" % (list(words), short(err)))
    n = scene_count(db)
    check(n == 0, "the database has %d scene(s) after a refused import" % n)
    return "exit 2 in %.1f s: %s" % (took, short(err, 140))


def baseline_import(c, d):
    db = c.path("baseline.db")
    rc, out, err, _ = c.cli(["import", "--db", db, d], 60)
    check(rc == 0, "setup: the unmodified dataset does not import: %s: %s" %
          (describe_rc(rc), short(err)))


@case("i.fifo")
def _(c):
    d, cmds = grid_dataset(c)
    baseline_import(c, d)
    f = stage_file(d, cmds[0]["id"], "sg", 1)
    os.remove(f)
    os.mkfifo(f)
    return refused_import(c, d, words=("fifo", "not a regular file"))


@case("i.dev_zero")
def _(c):
    d, cmds = grid_dataset(c)
    f = stage_file(d, cmds[0]["id"], "sg", 1)
    os.remove(f)
    os.symlink("/dev/zero", f)
    return refused_import(c, d, words=("device", "not a regular file"))


def sparse(path, size):
    with open(path, "r+b") as f:
        f.truncate(size)


@case("i.max_file_mb_flag")
def _(c):
    d, cmds = grid_dataset(c)
    f = stage_file(d, cmds[0]["id"], "sg", 1)
    sparse(f, 2 << 20)  # 2 MiB (the JSON then NUL bytes): refused before it is parsed
    return refused_import(c, d, extra=["--max-file-mb", "1"], words=("too large",))


@case("i.default_file_limit")
def _(c):
    d, cmds = grid_dataset(c)
    f = stage_file(d, cmds[0]["id"], "sg", 1)
    sparse(f, 65 << 20)  # over the default 64 MiB
    return refused_import(c, d, words=("too large",), timeout=30)


@case("i.threads")
def _(c):
    d, _ = grid_dataset(c)
    return refused_import(c, d, extra=["--threads", "100000"], words=("thread",))


@case("i.subtask_after_finish")
def _(c):
    d, cmds = grid_dataset(c)
    t = cmds[0]
    check(t["low"][-1] == "finish floor 0", "setup: task %d does not end with finish" % t["id"])
    n = len(t["low"])
    for kind in ("rg", "sg"):  # the extra stage exists, so only the order is wrong
        shutil.copy(stage_file(d, t["id"], kind, n - 1), stage_file(d, t["id"], kind, n))
    t["low"].append(t["low"][0])
    write_tasks(d, cmds)
    return refused_import(c, d, words=("finish",))


@case("i.label_mismatch")
def _(c):
    d, cmds = grid_dataset(c)
    t = cmds[0]
    action, rest = t["low"][0].split(" ", 1)
    label, node = rest.rsplit(" ", 1)
    wrong = "banana" if label != "banana" else "apple"
    t["low"][0] = "%s %s %s" % (action, wrong, node)
    write_tasks(d, cmds)
    return refused_import(c, d, words=("label", wrong))


# j. busy ---------------------------------------------------------------------

@case("j.apply_waits_for_lock")
def _(c):
    db = c.home_db()
    before = latest_stage(db)
    con = sqlite3.connect(db, timeout=10, isolation_level=None)
    try:
        con.execute("BEGIN IMMEDIATE")
        p = c.track(subprocess.Popen([c.sgdb, "apply", "--db", db, "--episode", "1",
                                      "move teacup 3"],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE))
        # Longer than SQLite's and the library's default of 5 s: the CLI's
        # writers wait --busy-timeout-ms (60 s) for a long import.
        time.sleep(6.5)
        early = p.poll()
    finally:
        con.execute("COMMIT")
        con.close()
    try:
        out, err = p.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        p.kill()
        raise Failure("apply still running 30 s after the lock was released")
    err = err.decode("utf-8", "replace")
    check(early is None or early != 0,
          "setup: apply succeeded while the lock was held (was it held?)")
    check(p.returncode == 0, "apply under a held lock: %s: %s" % (describe_rc(p.returncode),
                                                                 short(err)))
    check(latest_stage(db) == before + 1, "the stage was not written")
    return "apply waited 6.5 s for the lock and wrote stage %d" % (before + 1)


# k. big scene ----------------------------------------------------------------

def big_scene(path, total=20000):
    with open(HOME_SCENE) as f:
        g = json.load(f)
    nodes, edges = g["nodes"], g["edges"]
    next_id = max(n["id"] for n in nodes) + 1
    next_edge = max(e["id"] for e in edges) + 1

    def node(i, typ, label, ops, state=""):
        nodes.append({"id": i, "type": typ, "attributes": {
            "color": "white", "label": label, "position": [], "operation": ops, "state": state}})

    def edge(src, dst):
        nonlocal next_edge
        edges.append({"id": next_edge, "type": "in", "source": src, "target": dst,
                      "attributes": {"label": ""}})
        next_edge += 1
    room = next_id
    node(room, "room", "storage hall", [])
    edge(0, room)
    i, large = room + 1, None
    k = 0
    while len(nodes) < total:
        if k % 10 == 0:
            large = i
            node(i, "large_object", "shelf", ["place_to"])
            edge(room, i)
        else:
            node(i, "small_object", ["cup", "book", "apple", "box"][k % 4], ["pick"])
            edge(large, i)
        i += 1
        k += 1
    with open(path, "w") as f:
        json.dump({"version": g.get("version", "1.0"), "nodes": nodes, "edges": edges}, f)
    return len(nodes)


def require_planner(c):
    """Skip unless the shipped model is there and this sgdb has `plan`."""
    if not os.path.isfile(MODEL):
        raise Skip("no shipped model at %s" % MODEL)
    rc, _, _, _ = c.cli(["plan", "--help"], 30)
    if rc != 0:
        raise Skip("this sgdb has no planner (sgdb plan --help: %s)" % describe_rc(rc))


def skip_without_planner(resp):
    """A build without the planner (the sanitizer job's) answers plan ops so."""
    err = resp.get("error") or {} if isinstance(resp, dict) else {}
    if "without the planner" in str(err.get("message", "")):
        raise Skip("this sgdb was built without the planner")


def rss_mb(pid):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    return 0.0


@case("k.big_scene_plan_step")
def _(c):
    """A 20,000-node scene plans through its candidates within 4 GB."""
    require_planner(c)
    db = c.home_db()
    sg = c.path("big.sg.json")
    n = big_scene(sg)
    rc, out, err, took = c.cli(["observe", "--db", db, "--episode", "1", "--scene-graph", sg], 120)
    check(rc == 0, "observe of the %d-node scene: %s: %s" % (n, describe_rc(rc), short(err)))
    s = c.serve_tcp(db)
    cl = s.connect()
    t0 = time.monotonic()
    r = cl.ask({"op": "plan_step", "episode": 1,
                "instruction": "take the teacup to the kitchen table"}, 120)
    skip_without_planner(r)
    expect_ok(r, "plan_step on a %d-node scene" % n)
    took = time.monotonic() - t0
    peak = rss_mb(s.proc.pid)
    check(peak < 4096, "the server's peak RSS is %.0f MB (target < 4 GB)" % peak)
    ping_ok(cl, "ping on the same connection")
    return "planned %r in %.1f s, server peak RSS %.0f MB" % (r.get("subtask"), took, peak)


@case("k.scene_over_the_cap_refused")
def _(c):
    """A scene whose rooms alone are over --max-nodes is refused at once."""
    require_planner(c)
    db = c.home_db()
    s = c.serve_tcp(db, "--max-nodes", "4")
    cl = s.connect()
    t0 = time.monotonic()
    r = cl.ask({"op": "plan_step", "episode": 1}, 60)
    skip_without_planner(r)
    msg = expect_error(r, "too large",
                       "plan_step with --max-nodes 4 on the home scene (its rooms are more)")
    took = time.monotonic() - t0
    check("max_nodes" in msg, "the refusal does not name the cap: %s" % short(msg))
    t0 = time.monotonic()
    expect_error(cl.ask({"op": "plan_step", "episode": 1}, 10), "too large", "again")
    again = time.monotonic() - t0
    check(again < 1.0, "the refusal took %.2f s with the planner loaded (target < 1 s)" % again)
    ping_ok(cl, "ping on the same connection")
    return "too large in %.2f s (%.2f s with the model loading): %s" % (again, took, short(msg, 120))


# ---------------------------------------------------------------- runner

def run_case(sgdb, workdir, name, fn):
    ctx = Ctx(sgdb, workdir, name)
    timer = threading.Timer(CASE_LIMIT_S, ctx.cleanup)  # kills what the case waits on
    timer.daemon = True
    timer.start()
    t0 = time.monotonic()
    try:
        detail = fn(ctx) or ""
        status = "PASS"
    except Skip as e:
        status, detail = "SKIP", str(e)
    except Failure as e:
        status, detail = "FAIL", str(e)
    except Exception as e:  # a bug of the test, or an unexpected reply shape
        status = "FAIL"
        detail = "%s: %s (%s)" % (type(e).__name__, e,
                                  traceback.format_exc().strip().splitlines()[-3].strip())
    finally:
        timer.cancel()
        ctx.cleanup()
    if time.monotonic() - t0 > CASE_LIMIT_S:
        status, detail = "FAIL", "ran past %d s (its processes were killed): %s" % (
            CASE_LIMIT_S, detail)
    return status, "%.1fs" % (time.monotonic() - t0), detail


def main(argv):
    args = argv[1:]
    pats = []
    while "-k" in args:
        i = args.index("-k")
        pats.append(args[i + 1])
        del args[i:i + 2]
    if len(args) != 2:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    sgdb, workdir = os.path.abspath(args[0]), os.path.abspath(args[1])
    if not os.access(sgdb, os.X_OK):
        print("FAIL setup: %s is not an executable" % sgdb)
        return 1
    if not os.path.isfile(HOME_SCENE):
        print("FAIL setup: no home scene at %s (set SGDB_SOURCE_DIR)" % HOME_SCENE)
        return 1
    os.makedirs(workdir, exist_ok=True)
    failed = 0
    for name, fn in CASES:
        if pats and not any(p in name for p in pats):
            continue
        status, took, detail = run_case(sgdb, workdir, name, fn)
        failed += status == "FAIL"
        print("%s %s: %s [%s]" % (status, name, detail, took), flush=True)
    print("%d case(s) failed" % failed if failed else "all cases passed", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
