"""Taichi kernels of the flap mechanism (shipped as flaptaichi.kernels)."""
