"""Drawing a farm and a plan (render, matplotlib)."""
