"""Base class of every parameter section: unknown fields are errors, values are checked on assignment,
every number must be finite (NaN or infinity in a vehicle file or a --set is an input error), and
true/false is not taken for a number."""
from pydantic import BaseModel, ConfigDict, ValidationInfo, field_validator

_NUMBER_TYPES = (float, int, float | None, int | None)


class Section(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True, allow_inf_nan=False)

    @field_validator("*", mode="before")
    @classmethod
    def _no_bool_for_number(cls, v, info: ValidationInfo):
        if isinstance(v, bool) and cls.model_fields[info.field_name].annotation in _NUMBER_TYPES:
            raise ValueError(f"expected a number, not {str(v).lower()}")
        return v
