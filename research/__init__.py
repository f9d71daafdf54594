"""DET-MPH visual servoing for a humanoid aligning a screwdriver with tiny screws, reproduced in simulation.

Data flows one way: sim -> data -> train -> evaluate -> results -> plots.
"""
