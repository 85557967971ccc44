# bml_schema: targets are added by the module.
