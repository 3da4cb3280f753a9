"""Turn a filter spec into C: an emitter over CasADi instruction lists and templates."""
