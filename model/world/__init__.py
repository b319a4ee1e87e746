"""The formation's geometry: slots and shapes, obstacles, and the checks that hold at rest."""
