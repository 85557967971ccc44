"""Client for vagusd: BML over TCP, feedback as parsed elements, frames over HTTP.

    from vagus import Client
    with Client("127.0.0.1", 7500) as c:
        block = c.send('<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b1">'
                       '<head id="nod" lexeme="NOD"/></bml>')
        for fb in c.wait(block, timeout=10):
            print(fb.kind, fb.id)
"""

from .client import (BML_NS, VAGUS_NS, Client, Feedback, Instruction, InstructionRefused,
                     bml_document)

__all__ = ["BML_NS", "VAGUS_NS", "Client", "Feedback", "Instruction", "InstructionRefused",
           "bml_document"]
