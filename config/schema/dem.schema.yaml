$schema: "https://json-schema.org/draft/2020-12/schema"
$id: dem.schema.yaml
title: DEM settings of a scene
description: LAMMPS chute run (box, contacts, preparation, run length, output). Defaults are the paper's values.
type: object
additionalProperties: false
default: {}
properties: {}
