"""Model parameters: :class:`ModelParams`, the actuation modes and the shipped sets."""

from .io import ALIASES, available, design_model, from_dict, load, to_yaml, yaml_text
from .model import FILE_KEYS, PARAM_VECTOR_KEYS, PHYSICAL_KEYS, Actuation, ModelParams

__all__ = ["ALIASES", "Actuation", "FILE_KEYS", "ModelParams", "PARAM_VECTOR_KEYS",
           "PHYSICAL_KEYS", "available", "design_model", "from_dict", "load", "to_yaml",
           "yaml_text"]
