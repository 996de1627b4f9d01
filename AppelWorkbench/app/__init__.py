"""FreeCAD application layer: scene extraction, the ShadedView feature, TechDraw pages (no Qt here)."""
