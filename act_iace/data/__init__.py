"""ALOHA HDF5 episodes: reading, validation, writing, downsampling, normalisation, cache and dataset.

Submodules are imported explicitly (``from act_iace.data.episode import write_episode``) so that the
episode writer stays cheap to import (no torch) for the recorder (``act_iace.recording``).
"""
