//! Projector outputs over wgpu: headless (offscreen texture, read back) and, later, the fullscreen window
