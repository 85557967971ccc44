#!/usr/bin/env python3
"""Sends BML to vagusd through an ActiveMQ broker and prints every feedback element.

Start the broker (its STOMP connector on 61613) and `vagusd --stomp 127.0.0.1:61613`, then:

    python3 examples/activemq/send_bml.py examples/nod.bml
    python3 examples/activemq/send_bml.py --vrspeak Brad examples/nod.bml   # as VHMsg vrSpeak

It subscribes to the feedback topic, publishes each file as one text message on the request
topic (the topics of AsapRealizer's ActiveMQ adapter unless told otherwise), prints each
feedback element on a line of its own, and exits 0 once every block it sent has ended
(1 after --timeout). Needs Debian's python3-stomp.
"""
import argparse
import re
import sys
import threading

import stomp

BLOCK_ID = re.compile(r'<bml\b[^>]*?\bid\s*=\s*["\']([^"\']+)["\']')
END = re.compile(r'<blockProgress\b[^>]*?\bid\s*=\s*"([^"]+):end"')


def destination(name):
    return name if name.startswith("/") else "/topic/" + name


class Feedback(stomp.ConnectionListener):
    def __init__(self, waiting):
        self.waiting = set(waiting)
        self.lock = threading.Lock()
        self.done = threading.Event()
        self.subscribed = threading.Event()
        if not self.waiting:
            self.done.set()

    def on_receipt(self, frame):
        self.subscribed.set()

    def on_message(self, frame):
        body = frame.body
        print(body, flush=True)
        m = END.search(body)
        with self.lock:
            if m:
                self.waiting.discard(m.group(1))
            if not self.waiting:
                self.done.set()

    def on_error(self, frame):
        print("broker error: " + frame.headers.get("message", ""), file=sys.stderr)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="*", help="BML files, one message each; none: standard input")
    ap.add_argument("--broker", default="127.0.0.1:61613", help="HOST:PORT of the STOMP connector")
    ap.add_argument("--request", default="asap.bml.request", help="the request topic")
    ap.add_argument("--feedback", default="asap.bml.feedback", help="the feedback topic")
    ap.add_argument("--login", default=None)
    ap.add_argument("--passcode", default=None)
    ap.add_argument("--vrspeak", metavar="CHARACTER",
                    help="send each document as VHMsg 'vrSpeak CHARACTER user ID <act>...'")
    ap.add_argument("--timeout", type=float, default=30.0, help="seconds to wait for the ends")
    args = ap.parse_args()

    texts = [open(f, encoding="utf-8").read() for f in args.files] or [sys.stdin.read()]
    ids = [i for t in texts for i in BLOCK_ID.findall(t)]
    host, _, port = args.broker.rpartition(":")
    # No content-length: the broker then hands JMS clients a TextMessage.
    conn = stomp.Connection12([(host or "127.0.0.1", int(port))], auto_content_length=False,
                              heartbeats=(10000, 10000))
    listener = Feedback(ids)
    conn.set_listener("feedback", listener)
    conn.connect(args.login, args.passcode, wait=True)
    conn.subscribe(destination(args.feedback), id="feedback", ack="auto",
                   headers={"receipt": "subscribed"})
    if not listener.subscribed.wait(10):
        print("the broker did not confirm the subscription", file=sys.stderr)
        return 1
    for text in texts:
        if args.vrspeak:
            for n, doc in enumerate(re.findall(r"<bml\b.*?</bml>|<bml\b[^>]*/>", text, re.S)):
                m = BLOCK_ID.search(doc)
                utterance = m.group(1) if m else "utt%d" % n
                text = "vrSpeak %s user %s <act><participant id=\"%s\" role=\"actor\"/>%s</act>" % (
                    args.vrspeak, utterance, args.vrspeak, doc)
                conn.send(destination(args.request), text)
        else:
            conn.send(destination(args.request), text)
    ok = listener.done.wait(args.timeout)
    conn.disconnect()
    if not ok:
        print("blocks not ended within %.0f s: %s" % (args.timeout, ", ".join(sorted(listener.waiting))),
              file=sys.stderr)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
