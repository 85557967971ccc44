"""The Vagus client (standard library only). docs/DAEMON.md describes the protocol:
BML documents go to the daemon back to back; it answers one element per line (BML 1.0
feedback) plus <?vagus ...?> answers to control instructions."""

from __future__ import annotations

import os
import re
import socket
import time
import urllib.parse
import urllib.request
import xml.etree.ElementTree as ET
from collections import deque
from dataclasses import dataclass, field
from typing import Deque, Dict, Iterator, List, Optional, Union

BML_NS = "http://www.bml-initiative.org/bml/bml-1.0"
VAGUS_NS = "urn:vagus:bml:1.0"

# A feedback line longer than this is a broken stream, not feedback (the daemon's lines are
# a few hundred bytes; predictions of big blocks a few kilobytes).
MAX_LINE_BYTES = 1 << 20

# The daemon's limit on a token (vagus/server/token.h: kMaxTokenBytes).
MAX_TOKEN_BYTES = 256
TOKEN_ENVIRONMENT = "VAGUS_TOKEN"


def token_file_path(port: int) -> Optional[str]:
    """Where the daemon on `port` leaves its token: $XDG_RUNTIME_DIR/vagus/token-PORT, or
    ~/.cache/vagus/token-PORT without XDG_RUNTIME_DIR; None when neither is known."""
    name = f"token-{port}"
    runtime = os.environ.get("XDG_RUNTIME_DIR")
    if runtime:
        return os.path.join(runtime, "vagus", name)
    home = os.environ.get("HOME")
    if home:
        return os.path.join(home, ".cache", "vagus", name)
    return None


def find_token(port: int, token: Optional[str] = None) -> Optional[str]:
    """The token for the daemon on `port`: `token` if given, else $VAGUS_TOKEN, else the
    first line of its token file; None when there is none (an open loopback daemon)."""
    if token:
        return token
    env = os.environ.get(TOKEN_ENVIRONMENT)
    if env:
        return env
    path = token_file_path(port)
    if not path:
        return None
    try:
        with open(path, "rb") as f:
            first = f.read(MAX_TOKEN_BYTES + 2).split(b"\n", 1)[0]
    except OSError:
        return None
    text = first.decode("ascii", "replace").strip()
    return text or None


@dataclass
class Feedback:
    """One feedback element: kind is the local tag name (blockProgress, syncPointProgress,
    warningFeedback, predictionFeedback), id its id attribute."""

    kind: str
    id: str
    attrs: Dict[str, str]
    element: ET.Element
    line: str

    @property
    def block_id(self) -> str:
        return self.id.split(":", 1)[0]

    @property
    def global_time(self) -> Optional[float]:
        value = self.attrs.get("globalTime")
        return float(value) if value is not None else None

    def is_block_end(self, block_id: Optional[str] = None) -> bool:
        if self.kind != "blockProgress" or not self.id.endswith(":end"):
            return False
        return block_id is None or self.id == block_id + ":end"


@dataclass
class Instruction:
    """A <?vagus NAME ARGS?> answer: name ('time', 'status', 'still') and its text."""

    name: str
    text: str
    line: str
    fields: Dict[str, str] = field(default_factory=dict)


Item = Union[Feedback, Instruction]


class InstructionRefused(RuntimeError):
    """The daemon answered a control instruction with a warningFeedback (its text says why)."""

    def __init__(self, text: str, feedback: "Feedback"):
        super().__init__(text)
        self.feedback = feedback


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def parse_line(line: str) -> Optional[Item]:
    """Parses one line from the daemon; None for a blank or unreadable one."""
    line = line.strip()
    if not line:
        return None
    if line.startswith("<?vagus") and line.endswith("?>"):
        body = line[len("<?vagus"):-2].strip()
        name, _, text = body.partition(" ")
        fields = dict(re.findall(r"(\w+)=(\S+)", text))
        return Instruction(name, text.strip(), line, fields)
    try:
        element = ET.fromstring(line)
    except ET.ParseError:
        return None
    attrs = dict(element.attrib)
    return Feedback(_local(element.tag), attrs.get("id", ""), attrs, element, line)


def bml_document(block_id: str, body: str, vagus: bool = True) -> str:
    """Wraps behaviour elements into a <bml> root with the core (and vg:) namespaces."""
    ns = f' xmlns:vg="{VAGUS_NS}"' if vagus else ""
    return f'<bml xmlns="{BML_NS}"{ns} id="{block_id}">{body}</bml>'


def block_id_of(bml: str) -> Optional[str]:
    """The root element's id, or None when the document has none or cannot be parsed."""
    try:
        return ET.fromstring(bml).attrib.get("id")
    except ET.ParseError:
        match = re.search(r"<bml\b[^>]*?\sid\s*=\s*[\"']([^\"']*)[\"']", bml)
        return match.group(1) if match else None


class Client:
    """One connection to vagusd; feedback for this connection's blocks only."""

    def __init__(self, host: str = "127.0.0.1", port: int = 7500,
                 connect_timeout: float = 10.0, token: Optional[str] = None):
        """`token`: the daemon's token; by default $VAGUS_TOKEN, else its token file. When
        one is found, <?vagus auth TOKEN?> is the first line sent."""
        self.host = host
        self.token = find_token(port, token)
        self.sock = socket.create_connection((host, port), timeout=connect_timeout)
        self.sock.settimeout(None)
        self._buffer = b""
        self._backlog: Deque[Item] = deque()
        self._closed = False
        if self.token:
            self.sock.sendall(f"<?vagus auth {self.token}?>\n".encode("utf-8"))

    # -- sending ---------------------------------------------------------------------------
    def send(self, bml: str) -> Optional[str]:
        """Sends one BML document; returns its block id (the root's id attribute)."""
        self.sock.sendall(bml.encode("utf-8") + b"\n")
        return block_id_of(bml)

    def instruction(self, text: str) -> None:
        self.sock.sendall(f"<?vagus {text}?>\n".encode("utf-8"))

    # -- receiving -------------------------------------------------------------------------
    def _read_item(self, deadline: Optional[float]) -> Optional[Item]:
        """The next parsed line; None at end of stream. Raises TimeoutError at the deadline."""
        while True:
            newline = self._buffer.find(b"\n")
            if newline >= 0:
                line, self._buffer = self._buffer[:newline], self._buffer[newline + 1:]
                item = parse_line(line.decode("utf-8", "replace"))
                if item is not None:
                    return item
                continue
            if self._closed:
                return None
            if len(self._buffer) > MAX_LINE_BYTES:
                raise ValueError("feedback line over MAX_LINE_BYTES")
            if deadline is not None:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    raise TimeoutError("no feedback before the timeout")
                self.sock.settimeout(remaining)
            else:
                self.sock.settimeout(None)
            try:
                chunk = self.sock.recv(65536)
            except socket.timeout as exc:
                raise TimeoutError("no feedback before the timeout") from exc
            if not chunk:
                self._closed = True
            self._buffer += chunk

    def _next(self, deadline: Optional[float]) -> Optional[Item]:
        if self._backlog:
            return self._backlog.popleft()
        return self._read_item(deadline)

    def feedback(self, timeout: Optional[float] = None) -> Iterator[Item]:
        """Yields feedback (and <?vagus?> answers) as it arrives, until the daemon closes the
        connection, or until nothing arrives for `timeout` seconds (then it just stops)."""
        while True:
            try:
                item = self._next(None if timeout is None else time.monotonic() + timeout)
            except TimeoutError:
                return
            if item is None:
                return
            yield item

    def wait(self, block_id: str, timeout: Optional[float] = None,
             advance: Optional[float] = None) -> List[Feedback]:
        """Reads until <blockProgress id="BLOCK:end">; returns that block's feedback in order.
        Other items are kept for feedback(). With `advance` (virtual time) the clock is moved
        that many seconds whenever the stream goes quiet. Raises TimeoutError, or
        ConnectionError when the daemon closes first. A block the daemon refused never ends:
        its warningFeedback is in the list the TimeoutError's args carry."""
        deadline = None if timeout is None else time.monotonic() + timeout
        seen: List[Feedback] = []
        others: List[Item] = []
        advancing = False  # an advance is in flight: one at a time, so the clock never overshoots
        try:
            while True:
                if advance is not None and not advancing and not self._backlog \
                        and b"\n" not in self._buffer:
                    self.instruction(f"advance {advance}")
                    advancing = True
                item = self._next(deadline)
                if item is None:
                    raise ConnectionError("the daemon closed the connection")
                if isinstance(item, Feedback) and item.block_id == block_id:
                    seen.append(item)
                    if item.is_block_end(block_id):
                        return seen
                elif advancing and isinstance(item, Instruction) and item.name == "time":
                    advancing = False
                else:
                    others.append(item)
        except TimeoutError as exc:
            raise TimeoutError(f"block {block_id} did not end in time", seen) from exc
        finally:
            self._backlog.extend(others)

    def _answer(self, text: str, name: str, timeout: Optional[float],
                refusable: bool = False) -> Instruction:
        """Sends an instruction and waits for its answer. `refusable`: a warningFeedback
        without an id (how the daemon refuses an instruction) raises InstructionRefused."""
        self.instruction(text)
        deadline = None if timeout is None else time.monotonic() + timeout
        others: List[Item] = []
        try:
            while True:
                item = self._next(deadline)
                if item is None:
                    raise ConnectionError("the daemon closed the connection")
                if isinstance(item, Instruction) and item.name == name:
                    return item
                if (refusable and isinstance(item, Feedback) and item.kind == "warningFeedback"
                        and not item.id):
                    raise InstructionRefused("".join(item.element.itertext()).strip(), item)
                others.append(item)
        finally:
            self._backlog.extend(others)

    def advance(self, seconds: float, timeout: Optional[float] = 30.0) -> float:
        """Virtual time only: moves the clock and returns the new time."""
        return float(self._answer(f"advance {seconds}", "time", timeout).text)

    def time(self, timeout: Optional[float] = 30.0) -> float:
        """The daemon's clock (a barrier: earlier documents' feedback comes first)."""
        return float(self._answer("time", "time", timeout).text)

    def status(self, timeout: Optional[float] = 30.0) -> Dict[str, str]:
        return self._answer("status", "status", timeout).fields

    # -- recording a performance as a key-frame clip (docs/EXPRESSIONS.md) ------------------
    def clip_start(self, path: str, timeout: Optional[float] = 30.0) -> str:
        """Starts recording what the realizer produces; returns the path the clip will have
        (relative paths go under the daemon's --output-dir). Raises InstructionRefused."""
        return self._answer(f"clip start {path}", "clip", timeout, refusable=True).text.split(" ", 1)[1]

    def clip_stop(self, timeout: Optional[float] = 30.0) -> Instruction:
        """Ends the take once its file is written; the answer's fields hold frames, tracks,
        keys, duration and name (playable at once as <vg:animation name="NAME">)."""
        return self._answer("clip stop", "clip", timeout, refusable=True)

    # -- frames ----------------------------------------------------------------------------
    def frame(self, http_port: int, fmt: str = "png", timeout: float = 10.0) -> bytes:
        """The latest rendered frame from the daemon's HTTP server (/frame.png or .jpg)."""
        url = f"http://{self.host}:{http_port}/frame.{fmt}"
        if self.token:
            url += "?" + urllib.parse.urlencode({"token": self.token})
        with urllib.request.urlopen(url, timeout=timeout) as response:
            return response.read()

    # -- lifetime --------------------------------------------------------------------------
    def close(self) -> None:
        try:
            self.sock.close()
        finally:
            self._closed = True

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
