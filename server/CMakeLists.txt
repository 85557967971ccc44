# server: targets are added by the module.
