# The natural walker as it flies: twin_natural.yaml (the rate loop on the whole robot's inertia)
# with the legs of its last stage's clock (legs_natural.yaml: it stands below a crawl).  What
# configs/pipeline_gait.yaml's last stage trains on and its check flies: `twin legs check
# --config configs/twin_natural_walker.yaml --policy <the pipeline's policy.npz>`.
base: twin_natural.yaml
files:
  legs: legs_natural.yaml
