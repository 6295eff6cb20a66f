"""Vehicle-specific layers above the generic switched-potential machinery (one module per
vehicle: trims, low- and high-level controllers)."""
