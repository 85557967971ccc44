"""vagus.outputs against packets built here from the published layouts (docs/OUTPUTS.md)."""

import struct
import unittest

from vagus.outputs import DecodeError, LIVELINK_NAMES, decode_livelink, decode_osc, decode_vmc


def livelink_packet(values, frame=90, sub=0.0, rate=(60, 1), device=b"dev", subject=b"Ada"):
    return (struct.pack(">B", 6) + struct.pack(">i", len(device)) + device +
            struct.pack(">i", len(subject)) + subject +
            struct.pack(">ifiiB", frame, sub, rate[0], rate[1], len(values)) +
            struct.pack(f">{len(values)}f", *values))


def osc_string(s):
    b = s.encode() + b"\0"
    return b + b"\0" * (-len(b) % 4)


def osc_message(address, tags, *args):
    out = osc_string(address) + osc_string("," + tags)
    for tag, a in zip(tags, args):
        out += osc_string(a) if tag == "s" else struct.pack(">" + tag, a)
    return out


def osc_bundle(*messages):
    out = b"#bundle\0" + struct.pack(">Q", 1)
    for m in messages:
        out += struct.pack(">i", len(m)) + m
    return out


class LiveLinkTest(unittest.TestCase):
    def test_decodes_the_published_layout(self):
        values = [0.0] * 61
        values[LIVELINK_NAMES.index("jawOpen")] = 0.5
        values[LIVELINK_NAMES.index("leftEyeYaw")] = 0.25
        f = decode_livelink(livelink_packet(values))
        self.assertEqual(f["subject"], "Ada")
        self.assertEqual(f["deviceId"], "dev")
        self.assertEqual(f["rate"], [60, 1])
        self.assertAlmostEqual(f["time"], 1.5)
        self.assertEqual(f["values"]["jawOpen"], 0.5)
        self.assertEqual(f["values"]["leftEyeYaw"], 0.25)

    def test_refuses_what_is_not_a_packet(self):
        with self.assertRaises(DecodeError):
            decode_livelink(livelink_packet([0.0] * 52))
        with self.assertRaises(DecodeError):
            decode_livelink(livelink_packet([0.0] * 61)[:-3])
        with self.assertRaises(DecodeError):
            decode_livelink(b"\x05" + livelink_packet([0.0] * 61)[1:])


class VmcTest(unittest.TestCase):
    def test_decodes_a_bundle(self):
        data = osc_bundle(osc_message("/VMC/Ext/Blend/Val", "sf", "A", 0.75),
                          osc_message("/VMC/Ext/Blend/Apply", ""),
                          osc_message("/VMC/Ext/Bone/Pos", "sfffffff", "LeftEye",
                                      0.0, 0.0, 0.0, 0.0, -0.19866933, 0.0, 0.98006658),
                          osc_message("/VMC/Ext/OK", "i", 1),
                          osc_message("/VMC/Ext/T", "f", 2.5))
        self.assertEqual(len(decode_osc(data)), 5)
        f = decode_vmc(data)
        self.assertEqual(f["blends"], {"A": 0.75})
        self.assertTrue(f["applied"])
        self.assertEqual(f["ok"], 1)
        self.assertEqual(f["time"], 2.5)
        # A negative Unity yaw is a turn to the character's left: yaw > 0 back in its space.
        self.assertAlmostEqual(f["bones"]["LeftEye"]["yaw"], 0.4, places=5)


if __name__ == "__main__":
    unittest.main()
