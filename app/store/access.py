"""The stored access token (issue 8): its SHA-256, made once at first start."""

from __future__ import annotations

from sqlalchemy import delete, select
from sqlalchemy.orm import Session

from app.store.models import AccessToken


def stored_token_hash(session: Session) -> str | None:
    """The SHA-256 (hex) of the stored token, or None when there is none yet."""
    row = session.scalars(select(AccessToken).order_by(AccessToken.id.desc()).limit(1)).first()
    return None if row is None else row.token_sha256


def store_token_hash(session: Session, token_sha256: str) -> None:
    """Keep `token_sha256` as the only stored token (a previous one stops working)."""
    session.execute(delete(AccessToken))
    session.add(AccessToken(token_sha256=token_sha256))
