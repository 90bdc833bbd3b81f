"""The framework: FPP model loading, types, ports, component bases, time, the scheduler."""
