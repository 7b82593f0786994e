"""GARIC (AEN, ASN, SAM), the ZMP compensator (P2) and its cart-pole check."""
