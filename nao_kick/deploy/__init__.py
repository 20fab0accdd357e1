"""ONNX exporter and the onboard LoLA runtime (arrive with the deployment issue)."""
