"""Analyses of the twin: force-loop margins (Fig. 10), closed-loop response (Fig. 11)."""
