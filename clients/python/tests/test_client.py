"""The Python client against the real vagusd (VAGUSD names its binary) and its parsing alone."""

import http.server
import os
import subprocess
import threading
import unittest

import json
import shutil
import tempfile

from vagus import Client, Feedback, Instruction, InstructionRefused, bml_document
from vagus.client import block_id_of, parse_line

VAGUSD = os.environ.get("VAGUSD")


def start_daemon(*extra, env=None):
    args = [VAGUSD, "--virtual-time", "--bml-port", "0", "--no-render", "--no-http", *extra]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                            env=env)
    for line in proc.stdout:
        if line.startswith("bml-port="):
            return proc, int(line.strip().split("=", 1)[1])
    proc.kill()
    raise RuntimeError("vagusd did not print bml-port=N")


NOD = '<head id="nod" lexeme="NOD" start="0.2" end="1.2"/>'


class _WithDaemon(unittest.TestCase):
    """A vagusd per test (extra_args() on its command line) and a client connected to it."""

    def extra_args(self):
        return ()

    def setUp(self):
        self.proc, self.port = start_daemon(*self.extra_args())
        self.client = Client("127.0.0.1", self.port)

    def tearDown(self):
        self.client.close()
        self.proc.terminate()
        self.proc.wait(timeout=10)
        self.proc.stdout.close()


@unittest.skipUnless(VAGUSD, "VAGUSD is not set")
class DaemonTest(_WithDaemon):

    def test_send_returns_the_block_id(self):
        self.assertEqual(self.client.send(bml_document("b1", NOD)), "b1")

    def test_wait_returns_the_block_feedback_until_its_end(self):
        block = self.client.send(bml_document("b1", NOD))
        items = self.client.wait(block, timeout=10, advance=0.25)
        self.assertTrue(all(isinstance(fb, Feedback) for fb in items))
        self.assertTrue(items[-1].is_block_end("b1"))
        ids = [fb.id for fb in items]
        self.assertIn("b1:start", ids)
        self.assertIn("b1:nod:start", ids)
        # Virtual time makes the sync point times exact.
        start = next(fb for fb in items if fb.id == "b1:nod:start")
        self.assertAlmostEqual(start.global_time, 0.2, places=6)
        self.assertAlmostEqual(items[-1].global_time, 1.2, places=6)

    def test_feedback_iterator_parses_elements_and_instructions(self):
        self.client.send(bml_document("b2", NOD))
        self.client.instruction("advance 2")
        seen = []
        for item in self.client.feedback(timeout=5):
            seen.append(item)
            if isinstance(item, Instruction) and item.name == "time":
                break
        self.assertEqual(seen[-1].name, "time")
        self.assertAlmostEqual(float(seen[-1].text), 2.0)
        self.assertTrue(any(isinstance(f, Feedback) and f.is_block_end("b2") for f in seen))

    def test_other_blocks_feedback_is_kept_for_later(self):
        self.client.send(bml_document("first", '<head id="h" lexeme="NOD" start="0" end="3"/>'))
        second = self.client.send(bml_document("second", NOD))
        self.client.wait(second, timeout=10, advance=0.5)
        rest = self.client.wait("first", timeout=10, advance=0.5)
        self.assertTrue(rest[-1].is_block_end("first"))
        self.assertIn("first:start", [fb.id for fb in rest])

    def test_time_and_advance(self):
        self.assertAlmostEqual(self.client.time(), 0.0)
        self.assertAlmostEqual(self.client.advance(1.5), 1.5)
        self.assertAlmostEqual(self.client.time(), 1.5)
        self.assertEqual(self.client.status()["virtualTime"], "1")

    def test_invalid_bml_is_answered_with_a_warning(self):
        self.client.send('<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="bad">'
                         '<nosuchbehaviour id="x"/></bml>')
        self.client.time()  # a barrier: every line for the document has arrived
        warnings = [f for f in self.client.feedback(timeout=0.5)
                    if isinstance(f, Feedback) and f.kind == "warningFeedback"]
        self.assertTrue(warnings)
        self.assertEqual(warnings[0].block_id, "bad")

    def test_wait_times_out_on_a_block_that_does_not_end(self):
        block = self.client.send(bml_document("long", '<head id="h" lexeme="NOD" end="100"/>'))
        with self.assertRaises(TimeoutError):
            self.client.wait(block, timeout=0.3)  # no advance: the virtual clock stands still


@unittest.skipUnless(VAGUSD, "VAGUSD is not set")
class ClipTest(_WithDaemon):
    """clip_start / clip_stop: a session kept as a key-frame clip, and refusals raised."""

    def extra_args(self):
        self.dir = tempfile.mkdtemp(prefix="vagus_py_clip_")
        return ("--output-dir", self.dir)

    def tearDown(self):
        super().tearDown()
        shutil.rmtree(self.dir, ignore_errors=True)

    def test_a_take_is_written_and_refusals_raise(self):
        with self.assertRaises(InstructionRefused) as refused:
            self.client.clip_stop()
        self.assertIn("no clip being recorded", str(refused.exception))
        path = self.client.clip_start("take.json")
        self.assertEqual(path, os.path.join(self.dir, "take.json"))
        block = self.client.send(bml_document("n", NOD))
        self.client.advance(1.5)
        self.client.wait(block, timeout=5)
        answer = self.client.clip_stop()
        self.assertEqual(answer.fields["name"], "take")
        self.assertGreater(int(answer.fields["frames"]), 60)
        with open(path) as f:
            clip = json.load(f)
        self.assertEqual(clip["version"], 2)
        self.assertTrue(any(t["type"] == "head" and t["axis"] == "pitch" for t in clip["tracks"]))
        with self.assertRaises(InstructionRefused):
            self.client.clip_start("take.mp4")


class FrameTest(unittest.TestCase):
    """frame() against a stand-in HTTP server with the daemon's /frame.png contract."""

    def test_frame_fetches_png_bytes(self):
        png = b"\x89PNG\r\n\x1a\nfake"

        class Handler(http.server.BaseHTTPRequestHandler):
            def do_GET(self):
                if self.path != "/frame.png":
                    self.send_error(404)
                    return
                self.send_response(200)
                self.send_header("Content-Type", "image/png")
                self.send_header("Content-Length", str(len(png)))
                self.end_headers()
                self.wfile.write(png)

            def log_message(self, *args):
                pass

        server = http.server.HTTPServer(("127.0.0.1", 0), Handler)
        thread = threading.Thread(target=server.serve_forever, daemon=True)
        thread.start()
        try:
            # A client needs a BML connection; a listening socket that never answers will do.
            import socket
            listener = socket.socket()
            listener.bind(("127.0.0.1", 0))
            listener.listen()
            with Client("127.0.0.1", listener.getsockname()[1]) as c:
                self.assertEqual(c.frame(server.server_address[1]), png)
            listener.close()
        finally:
            server.shutdown()
            server.server_close()


TOKEN = "py-test_token.1"


@unittest.skipUnless(VAGUSD, "VAGUSD is not set")
class TokenTest(unittest.TestCase):
    """A daemon with a token in force, its token file in a private XDG_RUNTIME_DIR."""

    def setUp(self):
        self.runtime = tempfile.mkdtemp(prefix="vagus-py-")
        self.saved = {k: os.environ.get(k) for k in ("XDG_RUNTIME_DIR", "VAGUS_TOKEN")}
        os.environ["XDG_RUNTIME_DIR"] = self.runtime
        os.environ.pop("VAGUS_TOKEN", None)
        self.proc, self.port = start_daemon("--token", TOKEN, env=dict(os.environ))

    def tearDown(self):
        self.proc.terminate()
        self.proc.wait(timeout=10)
        self.proc.stdout.close()
        for key, value in self.saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
        shutil.rmtree(self.runtime, ignore_errors=True)

    def run_block(self, client):
        block = client.send(bml_document("t1", NOD))
        items = client.wait(block, timeout=10, advance=0.5)
        self.assertTrue(items[-1].is_block_end("t1"))

    def test_the_token_file_is_found_by_itself(self):
        path = os.path.join(self.runtime, "vagus", f"token-{self.port}")
        self.assertEqual(os.stat(path).st_mode & 0o777, 0o600)
        with Client("127.0.0.1", self.port) as client:
            self.assertEqual(client.token, TOKEN)
            self.run_block(client)

    def test_explicit_token_and_environment_win(self):
        os.environ["XDG_RUNTIME_DIR"] = os.path.join(self.runtime, "elsewhere")
        with Client("127.0.0.1", self.port, token=TOKEN) as client:
            self.run_block(client)
        os.environ["VAGUS_TOKEN"] = TOKEN
        with Client("127.0.0.1", self.port) as client:
            self.run_block(client)

    def test_without_the_token_the_connection_is_refused(self):
        os.environ["XDG_RUNTIME_DIR"] = os.path.join(self.runtime, "elsewhere")
        with Client("127.0.0.1", self.port) as client:
            self.assertIsNone(client.token)
            client.send(bml_document("t2", NOD))
            items = list(client.feedback(timeout=5))
            warnings = [f for f in items if isinstance(f, Feedback)
                        and f.kind == "warningFeedback"]
            self.assertEqual(len(warnings), 1, items)
            self.assertIn("<?vagus auth TOKEN?>", warnings[0].element.text or "")


class ParseTest(unittest.TestCase):
    def test_feedback_line(self):
        fb = parse_line('<blockProgress xmlns="http://www.bml-initiative.org/bml/bml-1.0" '
                        'id="b1:end" globalTime="2.500000" characterId="vagus"/>')
        self.assertEqual(fb.kind, "blockProgress")
        self.assertEqual(fb.block_id, "b1")
        self.assertTrue(fb.is_block_end("b1"))
        self.assertFalse(fb.is_block_end("b2"))
        self.assertEqual(fb.global_time, 2.5)

    def test_instruction_line(self):
        item = parse_line("<?vagus status time=1.0 clients=2 virtualTime=1?>")
        self.assertIsInstance(item, Instruction)
        self.assertEqual(item.name, "status")
        self.assertEqual(item.fields["clients"], "2")

    def test_garbage_is_skipped(self):
        self.assertIsNone(parse_line(""))
        self.assertIsNone(parse_line("<unclosed"))

    def test_block_id_of(self):
        self.assertEqual(block_id_of('<bml id="x"/>'), "x")
        self.assertEqual(block_id_of('<bml id="y"><broken'), "y")
        self.assertIsNone(block_id_of("<bml/>"))


if __name__ == "__main__":
    unittest.main()
