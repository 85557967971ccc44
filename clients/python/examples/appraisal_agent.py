"""Drives the agent through one appraisal (a pleasant, conducive surprise) and prints the
feedback until the block ends. Run vagusd first; pass --virtual-time to it and --advance here
to move its clock."""
import sys

from vagus import Client, bml_document

with Client("127.0.0.1", int(sys.argv[1]) if len(sys.argv) > 1 else 7500) as agent:
    block = agent.send(bml_document("joy", '<vg:appraisal id="a" novelty="0.8" pleasantness="0.9" '
                                    'goalConduciveness="0.7" copingPotential="0.6" end="3"/>'))
    for fb in agent.wait(block, timeout=30, advance=0.5 if "--advance" in sys.argv else None):
        print(fb.line)
