"""Base class of every parameter section: unknown fields are errors, values are checked on assignment."""
from pydantic import BaseModel, ConfigDict


class Section(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)
