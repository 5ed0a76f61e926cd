"""Generated data: built-in motions now; the synthetic character generator and real-rig loader later."""
