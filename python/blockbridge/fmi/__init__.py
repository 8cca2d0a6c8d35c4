"""FMI co-simulation: blockbridge plants as FMUs, and FMUs as blocks (bb.blocks.FMU)."""
