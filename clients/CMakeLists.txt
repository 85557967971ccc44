# clients: targets are added by the module.
