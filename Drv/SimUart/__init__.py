"""Drv.SimUart: simulated UART component, its frame format and the serial link model."""
