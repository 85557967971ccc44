# shaders: targets are added by the module.
