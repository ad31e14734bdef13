"""sparseface: synthetic sparse face data for training, straight into numpy.

Everything is deterministic per seed (PROTOCOLS.md) and releases the GIL while
it computes, so DataLoader workers scale with cores.

    import sparseface as sf
    synth = sf.Synthesizer()                  # face model from SPARSEFACE_FACEMODEL or ../shared/facemodel
    pair = synth.registration_pair(5)         # a training pair (identity seed 5)
    pair["maps"].shape                        # (6, 256, 256): source x, y, z then target x, y, z
"""
from ._sparseface import *  # noqa: F401,F403
from ._sparseface import __doc__  # noqa: F401
