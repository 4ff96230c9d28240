# The natural walker as it flies: twin_natural.yaml (the rate loop on the whole robot's inertia)
# with the legs of its last stages' clock (legs_natural.yaml: it stands below a crawl), the
# autopilot at 200 Hz: what configs/pipeline_gait.yaml's `stand` stage trains on.  Its last
# stage and its check fly the same at 500 Hz (twin_natural_500hz.yaml).
base: twin_natural.yaml
files:
  legs: legs_natural.yaml
