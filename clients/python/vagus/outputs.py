"""Receivers for vagusd's face outputs (standard library only): LiveLink Face packets and the
VMC protocol's OSC bundles, decoded from the published formats (docs/OUTPUTS.md), so that
they check the daemon's senders independently.

    python3 -m vagus.outputs livelink --port 11111     # one JSON object per packet
    python3 -m vagus.outputs vmc --port 39539

    from vagus.outputs import decode_livelink, decode_vmc
    frame = decode_livelink(datagram)    # frame["values"]["jawOpen"], frame["time"]
"""

from __future__ import annotations

import argparse
import json
import math
import select
import socket
import struct
import sys
import time
from typing import Any, Dict, List, Optional, Tuple

# ARFaceAnchor.BlendShapeLocation in the order Unreal's EARFaceBlendShape (and so the Live
# Link Face app) lists them, then the head and eye rotations: 61 values.
LIVELINK_NAMES = [
    "eyeBlinkLeft", "eyeLookDownLeft", "eyeLookInLeft", "eyeLookOutLeft", "eyeLookUpLeft",
    "eyeSquintLeft", "eyeWideLeft",
    "eyeBlinkRight", "eyeLookDownRight", "eyeLookInRight", "eyeLookOutRight", "eyeLookUpRight",
    "eyeSquintRight", "eyeWideRight",
    "jawForward", "jawLeft", "jawRight", "jawOpen",
    "mouthClose", "mouthFunnel", "mouthPucker", "mouthLeft", "mouthRight",
    "mouthSmileLeft", "mouthSmileRight", "mouthFrownLeft", "mouthFrownRight",
    "mouthDimpleLeft", "mouthDimpleRight", "mouthStretchLeft", "mouthStretchRight",
    "mouthRollLower", "mouthRollUpper", "mouthShrugLower", "mouthShrugUpper",
    "mouthPressLeft", "mouthPressRight", "mouthLowerDownLeft", "mouthLowerDownRight",
    "mouthUpperUpLeft", "mouthUpperUpRight",
    "browDownLeft", "browDownRight", "browInnerUp", "browOuterUpLeft", "browOuterUpRight",
    "cheekPuff", "cheekSquintLeft", "cheekSquintRight", "noseSneerLeft", "noseSneerRight",
    "tongueOut",
    "headYaw", "headPitch", "headRoll",
    "leftEyeYaw", "leftEyePitch", "leftEyeRoll",
    "rightEyeYaw", "rightEyePitch", "rightEyeRoll",
]
LIVELINK_VERSION = 6
# A datagram is at most 64 KiB; the packets are a few hundred bytes.
MAX_DATAGRAM = 65535


class DecodeError(ValueError):
    pass


def _take(data: bytes, at: int, n: int) -> bytes:
    if n < 0 or at + n > len(data):
        raise DecodeError(f"packet ends at {len(data)} bytes, wanted {at + n}")
    return data[at:at + n]


def _string(data: bytes, at: int) -> Tuple[str, int]:
    # Unreal's network serializer: a big-endian int32 length, then that many UTF-8 bytes.
    (n,) = struct.unpack(">i", _take(data, at, 4))
    if n < 0 or n > 1024:
        raise DecodeError(f"string length {n}")
    return _take(data, at + 4, n).decode("utf-8"), at + 4 + n


def decode_livelink(data: bytes) -> Dict[str, Any]:
    """One Live Link Face packet: version (uint8), device id and subject name (strings), the
    frame time (int32 frame, float sub-frame, int32 rate numerator and denominator), a count
    (uint8) and that many big-endian floats."""
    (version,) = struct.unpack(">B", _take(data, 0, 1))
    if version != LIVELINK_VERSION:
        raise DecodeError(f"packet version {version}, expected {LIVELINK_VERSION}")
    device, at = _string(data, 1)
    subject, at = _string(data, at)
    frame, sub_frame, num, den, count = struct.unpack(">ifiiB", _take(data, at, 17))
    at += 17
    if count != len(LIVELINK_NAMES):
        raise DecodeError(f"{count} values, expected {len(LIVELINK_NAMES)}")
    values = struct.unpack(f">{count}f", _take(data, at, 4 * count))
    if at + 4 * count != len(data):
        raise DecodeError(f"{len(data) - at - 4 * count} bytes after the values")
    return {
        "version": version,
        "deviceId": device,
        "subject": subject,
        "frame": frame,
        "subFrame": sub_frame,
        "rate": [num, den],
        "time": (frame + sub_frame) * den / num if num > 0 and den > 0 else None,
        "values": dict(zip(LIVELINK_NAMES, values)),
    }


# ---- OSC 1.0 -------------------------------------------------------------------------------

def _osc_string(data: bytes, at: int) -> Tuple[str, int]:
    end = data.find(b"\0", at)
    if end < 0:
        raise DecodeError("unterminated OSC string")
    text = data[at:end].decode("utf-8")
    return text, (end + 4) & ~3  # padded with NULs to a multiple of four


def decode_osc_message(data: bytes) -> Tuple[str, List[Any]]:
    address, at = _osc_string(data, 0)
    if at >= len(data):
        return address, []
    tags, at = _osc_string(data, at)
    if not tags.startswith(","):
        raise DecodeError(f"type tags {tags!r}")
    args: List[Any] = []
    for tag in tags[1:]:
        if tag == "f":
            (v,) = struct.unpack(">f", _take(data, at, 4))
            at += 4
        elif tag == "i":
            (v,) = struct.unpack(">i", _take(data, at, 4))
            at += 4
        elif tag == "d":
            (v,) = struct.unpack(">d", _take(data, at, 8))
            at += 8
        elif tag == "s":
            v, at = _osc_string(data, at)
        elif tag in "TF":
            v = tag == "T"
        else:
            raise DecodeError(f"OSC type {tag!r} not handled")
        args.append(v)
    return address, args


def decode_osc(data: bytes, depth: int = 0) -> List[Tuple[str, List[Any]]]:
    """Every message in a packet, bundles (nested up to 8 deep) flattened in order."""
    if depth > 8:
        raise DecodeError("bundles nested too deep")
    if not data.startswith(b"#bundle\0"):
        return [decode_osc_message(data)]
    at = 16  # "#bundle\0" and the 8-byte time tag
    out: List[Tuple[str, List[Any]]] = []
    while at < len(data):
        (n,) = struct.unpack(">i", _take(data, at, 4))
        out.extend(decode_osc(_take(data, at + 4, n), depth + 1))
        at += 4 + n
    return out


def _yaw_pitch(q: List[float]) -> Tuple[float, float]:
    """A Unity rotation's yaw and pitch (Unity's Euler order: Z, then X, then Y), given back
    in the character's space: yaw > 0 to the character's left, pitch > 0 up."""
    x, y, z, w = q
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * x - y * z))))
    yaw = math.atan2(2 * (w * y + x * z), 1 - 2 * (x * x + y * y))
    return -yaw, -pitch


def decode_vmc(data: bytes) -> Dict[str, Any]:
    """One VMC bundle: blend shape values by name, bones (position, rotation, and for the head
    and eyes the character-space yaw and pitch), OK and T."""
    frame: Dict[str, Any] = {"blends": {}, "bones": {}, "applied": False, "ok": None, "time": None}
    for address, args in decode_osc(data):
        if address == "/VMC/Ext/Blend/Val" and len(args) == 2:
            frame["blends"][args[0]] = args[1]
        elif address == "/VMC/Ext/Blend/Apply":
            frame["applied"] = True
        elif address == "/VMC/Ext/Bone/Pos" and len(args) == 8:
            yaw, pitch = _yaw_pitch(args[4:8])
            frame["bones"][args[0]] = {"position": args[1:4], "rotation": args[4:8],
                                       "yaw": yaw, "pitch": pitch}
        elif address == "/VMC/Ext/OK" and args:
            frame["ok"] = args[0]
        elif address == "/VMC/Ext/T" and args:
            frame["time"] = args[0]
    return frame


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(description="Receive vagusd's face outputs, print JSON lines")
    p.add_argument("protocol", choices=["livelink", "vmc"])
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=0, help="0: a free one, printed as port=N")
    p.add_argument("--count", type=int, default=0, help="stop after N packets, 0: never")
    p.add_argument("--until-time", type=float, default=None,
                   help="stop after the first frame at or after this time")
    p.add_argument("--timeout", type=float, default=0.0, help="stop after S seconds, 0: never")
    a = p.parse_args(argv)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    sock.bind((a.host, a.port))
    print(f"port={sock.getsockname()[1]}", flush=True)
    decode = decode_livelink if a.protocol == "livelink" else decode_vmc
    deadline = time.monotonic() + a.timeout if a.timeout > 0 else None
    got = 0
    while a.count <= 0 or got < a.count:
        wait = None if deadline is None else deadline - time.monotonic()
        if wait is not None and wait <= 0:
            break
        ready, _, _ = select.select([sock], [], [], wait)
        if not ready:
            continue
        data = sock.recv(MAX_DATAGRAM)
        try:
            frame = decode(data)
        except (DecodeError, UnicodeDecodeError, struct.error) as e:
            print(json.dumps({"error": str(e), "bytes": len(data)}), flush=True)
            continue
        frame["bytes"] = len(data)
        print(json.dumps(frame), flush=True)
        got += 1
        t = frame.get("time")
        if a.until_time is not None and t is not None and t >= a.until_time - 1e-6:
            break
    return 0


if __name__ == "__main__":
    sys.exit(main())
