"""The rig's discrete controls (RT computer): force loop (eq. 1), modulating position loop (Fig. 4),
sensors with A/D, transport delay (§2.4)."""
