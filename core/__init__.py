"""blastfsi core: interfaces, scene model, registry, integrator, outputs, CLI (no physics)."""
