"""The NAO robot description: parameter table, LoLA conventions and the model generators."""
