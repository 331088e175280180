"""Shipped configuration files (TOML)."""
