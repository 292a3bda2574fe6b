"""Built-in blastfsi plugins: solvers, solids, materials."""
