#!/usr/bin/env python3
"""sgdb shell on a terminal (a pty): Ctrl-C cancels the line being typed and
interrupts a running statement without leaving the shell, Tab completes
functions and meta-commands, and the history file is written.

    shell_pty_test.py SGDB_BINARY SCENE_GRAPH_JSON
"""
import os
import pty
import select
import subprocess
import sys
import tempfile
import time

SGDB, SCENE = sys.argv[1], sys.argv[2]
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


with tempfile.TemporaryDirectory() as home:
    db = os.path.join(home, "home.db")
    subprocess.run([SGDB, "add-scene", "--db", db, "--name", "home", SCENE], check=True,
                   stdout=subprocess.DEVNULL)
    pid, fd = pty.fork()
    if pid == 0:
        os.environ["HOME"] = home
        os.execv(SGDB, [SGDB, "shell", "--db", db])
    out = b""

    def read_until(token, timeout=10.0):
        """Reads the terminal until `token` shows (or the time is up)."""
        global out
        end = time.time() + timeout
        while time.time() < end and token.encode() not in out:
            r, _, _ = select.select([fd], [], [], 0.05)
            if r:
                try:
                    out += os.read(fd, 4096)
                except OSError:
                    return False
        return token.encode() in out

    def send(text, wait_for=None, timeout=10.0):
        global out
        out = b""
        os.write(fd, text.encode())
        return read_until(wait_for, timeout) if wait_for else True

    check(read_until("sgdb> "), "the shell prompts")
    send("SELECT 1\r", "...> ")
    time.sleep(0.3)  # a person's pause: the line editor is waiting for a key
    check(send("\x03", "sgdb> "), "Ctrl-C on a half-typed statement gives a fresh prompt")
    check(send("SELECT 22;\r", "| 22 |"), "the dropped text is not part of the next statement")
    send("WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c) "
         "SELECT count(*) FROM c;\r")
    time.sleep(0.8)
    check(send("\x03", "interrupted"), "Ctrl-C interrupts a running statement")
    check(read_until("sgdb> "), "and the shell goes on")
    check(send("SELECT 33;\r", "| 33 |"), "the session still answers")
    check(send("SELECT * FROM scene_a\t(1, 0);\r", "scene_at: no episode 1"),
          "Tab completes a table-valued function (scene_a -> scene_at)")
    check(send(".tab\t\r", "v_episodes"), "Tab completes a meta-command (.tab -> .tables)")
    send(".quit\r")
    _, status = os.waitpid(pid, 0)
    check(os.waitstatus_to_exitcode(status) == 0, ".quit leaves with exit 0")
    hist = os.path.join(home, ".sgdb_history")
    text = open(hist, errors="replace").read() if os.path.exists(hist) else "(no file)"
    text = text.replace("\\040", " ")  # libedit's history file escapes spaces
    check("SELECT 22;" in text, "the history file holds the session's statements: " + repr(text))

sys.exit(1 if failures else 0)
