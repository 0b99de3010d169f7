"""ACT and Inter-Arm Coordinated transformer Encoder (IACE) policies for bimanual manipulation."""

__version__ = "0.1.0"
