"""Reading users' files into plain values and writing rigged results; all validation of user input lives here."""

from .errors import InputError
from .mesh import Frame, Material, Mesh, Part, Texture
from .read import read_character
from .splats import Splats

__all__ = ["InputError", "Frame", "Material", "Mesh", "Part", "Texture", "Splats", "read_character"]
