# The Ishigami function through the study pipeline: a check of the Sobol' analysis against the known
# indices (a 7, b 0.1: S1 0.314, 0.442, 0; ST 0.558, 0.442, 0.244). 1024 base samples: 5120 rows.
# phevsim study examples/ishigami_sobol.yaml --workers 2
name: ishigami_sobol
events: [{type: ishigami, a: 7.0, b: 0.1}]
outputs: [ishigami.y]
inputs:
  x1: {low: -3.141592653589793, high: 3.141592653589793}
  x2: {low: -3.141592653589793, high: 3.141592653589793}
  x3: {low: -3.141592653589793, high: 3.141592653589793}
sampling: {samples: 1024, seed: 1}
analysis: [sobol]
