"""headland_turns: smooth headland turns for tractors, and the steering that drives them."""

__version__ = '0.1.0'
