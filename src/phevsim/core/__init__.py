"""The model's core: the parameter schema, the generated layouts, the compiled loop and the simulation."""
