/* STM32F405 registers used by this firmware (RM0090 reference manual, Rev 19; no vendor headers).
 * Only what the drivers touch, as volatile structs at their bus addresses.
 *
 * Built with FW_REGFILE (host tests only), the same names point at a register file in RAM that
 * the test owns (hal/host/stm32f4_model.c), and the few CPU instructions (cpsie, wfi, dsb) and
 * every hardware wait loop call into the model, so the hardware image's own HAL runs on the host
 * against a model of the chip. */
#ifndef HAL_STM32F4_REGS_H
#define HAL_STM32F4_REGS_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#define REG volatile uint32_t

typedef struct { /* RM0090 §7.3 (RCC for STM32F405xx/07xx) */
    REG CR, PLLCFGR, CFGR, CIR, AHB1RSTR, AHB2RSTR, AHB3RSTR, _r0, APB1RSTR, APB2RSTR, _r1[2];
    REG AHB1ENR, AHB2ENR, AHB3ENR, _r2, APB1ENR, APB2ENR, _r3[2];
    REG AHB1LPENR, AHB2LPENR, AHB3LPENR, _r4, APB1LPENR, APB2LPENR, _r5[2];
    REG BDCR, CSR, _r6[2], SSCGR, PLLI2SCFGR;
} rcc_t;
#define RCC_CR_HSION (1u << 0)
#define RCC_CR_HSIRDY (1u << 1)
#define RCC_CR_HSEON (1u << 16)
#define RCC_CR_HSERDY (1u << 17)
#define RCC_CR_HSEBYP (1u << 18)
#define RCC_CR_CSSON (1u << 19)
#define RCC_CR_PLLON (1u << 24)
#define RCC_CR_PLLRDY (1u << 25)
#define RCC_PLLCFGR_RESERVED 0xF0BC8000u /* bits that must keep their reset value (§7.3.2) */
#define RCC_PLLCFGR_SRC_HSE (1u << 22)
#define RCC_CFGR_SW_MASK 3u
#define RCC_CFGR_SW_PLL 2u
#define RCC_CFGR_SWS_MASK (3u << 2)
#define RCC_CFGR_SWS_PLL (2u << 2)
#define RCC_CIR_CSSF (1u << 7)
#define RCC_CIR_CSSC (1u << 23)
#define RCC_CSR_LSION (1u << 0)
#define RCC_CSR_RMVF (1u << 24)
#define RCC_CSR_BORRSTF (1u << 25)
#define RCC_CSR_PINRSTF (1u << 26)
#define RCC_CSR_PORRSTF (1u << 27)
#define RCC_CSR_SFTRSTF (1u << 28)
#define RCC_CSR_IWDGRSTF (1u << 29)
#define RCC_CSR_WWDGRSTF (1u << 30)
#define RCC_CSR_LPWRRSTF (1u << 31)
/* Enable bits. */
#define RCC_AHB1ENR_GPIOA (1u << 0)
#define RCC_AHB1ENR_GPIOB (1u << 1)
#define RCC_AHB1ENR_GPIOC (1u << 2)
#define RCC_APB1ENR_SPI2 (1u << 14)
#define RCC_APB1ENR_PWR (1u << 28)
#define RCC_APB2ENR_USART1 (1u << 4)
#define RCC_APB2ENR_ADC1 (1u << 8)
#define RCC_APB2ENR_SPI1 (1u << 12)

typedef struct { /* §8.4 */
    REG MODER, OTYPER, OSPEEDR, PUPDR, IDR, ODR, BSRR, LCKR, AFR[2];
} gpio_t;
/* Two-bit fields per pin: MODER, OSPEEDR, PUPDR. */
#define GPIO_MODE_OUT 1u
#define GPIO_MODE_AF 2u
#define GPIO_MODE_ANALOG 3u
#define GPIO_SPEED_FAST 2u /* "fast": 25–50 MHz class at 40–50 pF (DS8626, I/O AC characteristics) */
#define GPIO_PULL_UP 1u
#define GPIO_PULL_DOWN 2u

typedef struct { /* §30.6 */
    REG SR, DR, BRR, CR1, CR2, CR3, GTPR;
} usart_t;
#define USART_SR_ORE (1u << 3)
#define USART_SR_RXNE (1u << 5)
#define USART_SR_TC (1u << 6)
#define USART_SR_TXE (1u << 7)
#define USART_CR1_RE (1u << 2)
#define USART_CR1_TE (1u << 3)
#define USART_CR1_RXNEIE (1u << 5)
#define USART_CR1_TXEIE (1u << 7)
#define USART_CR1_UE (1u << 13)
#define USART_CR3_RTSE (1u << 8)
#define USART_CR3_CTSE (1u << 9)

typedef struct { /* §28.5 */
    REG CR1, CR2, SR, DR, CRCPR, RXCRCR, TXCRCR, I2SCFGR, I2SPR;
} spi_t;
#define SPI_CR1_CPHA (1u << 0)
#define SPI_CR1_CPOL (1u << 1)
#define SPI_CR1_MSTR (1u << 2)
#define SPI_CR1_BR_SHIFT 3
#define SPI_CR1_SPE (1u << 6)
#define SPI_CR1_SSI (1u << 8)
#define SPI_CR1_SSM (1u << 9)
#define SPI_SR_RXNE (1u << 0)
#define SPI_SR_TXE (1u << 1)
#define SPI_SR_BSY (1u << 7)

typedef struct { /* §3.9 */
    REG ACR, KEYR, OPTKEYR, SR, CR, OPTCR;
} flash_t;
#define FLASH_ACR_LATENCY_MASK 7u
#define FLASH_ACR_PRFTEN (1u << 8)
#define FLASH_ACR_ICEN (1u << 9)
#define FLASH_ACR_DCEN (1u << 10)
#define FLASH_ACR_ICRST (1u << 11)
#define FLASH_ACR_DCRST (1u << 12)
#define FLASH_SR_BSY (1u << 16)
#define FLASH_SR_ERRORS 0xF2u /* PGSERR PGPERR PGAERR WRPERR OPERR */
#define FLASH_CR_PG (1u << 0)
#define FLASH_CR_SER (1u << 1)
#define FLASH_CR_SNB_SHIFT 3
#define FLASH_CR_PSIZE_32 (2u << 8)
#define FLASH_CR_STRT (1u << 16)
#define FLASH_CR_LOCK (1u << 31)
#define FLASH_OPTCR_OPTLOCK (1u << 0)
#define FLASH_OPTCR_OPTSTRT (1u << 1)
#define FLASH_OPTCR_BOR_LEV_MASK (3u << 2) /* 00 = level 3 (2.7 V), 11 = off (factory) */
#define FLASH_KEY1 0x45670123u
#define FLASH_KEY2 0xCDEF89ABu
#define FLASH_OPTKEY1 0x08192A3Bu
#define FLASH_OPTKEY2 0x4C5D6E7Fu

typedef struct { /* §5.4 (STM32F405xx/07xx) */
    REG CR, CSR;
} pwr_t;
#define PWR_CR_PVDE (1u << 4)
#define PWR_CR_PLS_SHIFT 5 /* 111 = 2.9 V */
#define PWR_CR_VOS (1u << 14)
#define PWR_CSR_PVDO (1u << 2)

typedef struct { /* §13.13 */
    REG SR, CR1, CR2, SMPR1, SMPR2, JOFR[4], HTR, LTR, SQR1, SQR2, SQR3, JSQR, JDR[4], DR;
} adc_t;
typedef struct {
    REG CSR, CCR, CDR;
} adc_common_t;
#define ADC_SR_EOC (1u << 1)
#define ADC_CR2_ADON (1u << 0)
#define ADC_CR2_SWSTART (1u << 30)
#define ADC_CCR_ADCPRE_SHIFT 16
#define ADC_CCR_TSVREFE (1u << 23)
#define ADC_CHANNEL_VREFINT 17u

typedef struct { /* §21.4 */
    REG KR, PR, RLR, SR;
} iwdg_t;
#define IWDG_KEY_RELOAD 0xAAAAu
#define IWDG_KEY_UNLOCK 0x5555u
#define IWDG_KEY_START 0xCCCCu
#define IWDG_SR_PVU (1u << 0)
#define IWDG_SR_RVU (1u << 1)

typedef struct { /* Cortex-M4 SysTick (PM0214 §4.5) */
    REG CTRL, LOAD, VAL, CALIB;
} systick_t;

/* The vector table address: a pointer-sized register in the host's register file. */
#if FW_REGFILE
typedef uintptr_t vtor_t;
#else
typedef uint32_t vtor_t;
#endif

#define SCB_ICSR_PENDSTSET (1u << 26)
#define DBGMCU_APB1_FZ_IWDG_STOP (1u << 12)
#define IRQ_USART1 37
#define N_IRQ 82 /* STM32F405 */

#if FW_REGFILE
/* Host tests: every peripheral in one register file that hal/host/stm32f4_model.c owns. */
typedef struct {
    rcc_t rcc;
    gpio_t gpioa, gpiob, gpioc;
    usart_t usart1;
    spi_t spi1, spi2;
    flash_t flash;
    pwr_t pwr;
    adc_t adc1;
    adc_common_t adc;
    iwdg_t iwdg;
    systick_t systick;
    REG icsr, aircr, cpacr, dbgmcu_apb1_fz;
    volatile vtor_t vtor;
    REG nvic_iser[8];
    REG nvic_icer[8];
    volatile uint8_t nvic_ipr[N_IRQ];
    uint8_t uid[12];                    /* 0x1FFF7A10 */
    uint16_t vrefint_cal;               /* 0x1FFF7A2A */
    uint8_t flash_slots[2][128 * 1024]; /* sectors 10 and 11 */
} stm32_regfile_t;
extern stm32_regfile_t stm32_regfile;
void stm32_model_poll(void);
void stm32_model_irq_enable(void);
void stm32_model_wfi(void);
__attribute__((noreturn)) void stm32_model_halt(void);
#define RCC (&stm32_regfile.rcc)
#define GPIOA (&stm32_regfile.gpioa)
#define GPIOB (&stm32_regfile.gpiob)
#define GPIOC (&stm32_regfile.gpioc)
#define USART1 (&stm32_regfile.usart1)
#define SPI1 (&stm32_regfile.spi1)
#define SPI2 (&stm32_regfile.spi2)
#define FLASH (&stm32_regfile.flash)
#define PWR (&stm32_regfile.pwr)
#define ADC1 (&stm32_regfile.adc1)
#define ADC_COMMON (&stm32_regfile.adc)
#define IWDG (&stm32_regfile.iwdg)
#define SYSTICK (&stm32_regfile.systick)
#define SCB_ICSR stm32_regfile.icsr
#define SCB_AIRCR stm32_regfile.aircr
#define SCB_CPACR stm32_regfile.cpacr
#define SCB_VTOR stm32_regfile.vtor
#define DBGMCU_APB1_FZ stm32_regfile.dbgmcu_apb1_fz
#define NVIC_ISER stm32_regfile.nvic_iser
#define NVIC_ICER stm32_regfile.nvic_icer
#define NVIC_IPR stm32_regfile.nvic_ipr
#define UID_BASE ((const volatile uint8_t *)stm32_regfile.uid)
#define VREFINT_CAL (stm32_regfile.vrefint_cal)
#define FLASH_SLOT_BASE(slot) ((uintptr_t)stm32_regfile.flash_slots[slot])
/* Every hardware wait loop calls this: the model moves its time on and sets the status bits. */
#define HW_POLL() stm32_model_poll()
/* Code that must run from SRAM (it runs while the flash is busy): a section the model can see. */
#define RAMFUNC __attribute__((section("ramfunc"), noinline))
void stm32_model_flash_read(void *dst, uintptr_t addr, size_t n);
static inline void flash_read_bytes(void *dst, uintptr_t addr, size_t n) { stm32_model_flash_read(dst, addr, n); }
static inline void cpu_irq_enable(void) { stm32_model_irq_enable(); }
static inline void cpu_wfi(void) { stm32_model_wfi(); }
static inline void cpu_dsb(void) {}
static inline void cpu_isb(void) {}
#else
#define RCC ((rcc_t *)0x40023800u)
#define GPIOA ((gpio_t *)0x40020000u)
#define GPIOB ((gpio_t *)0x40020400u)
#define GPIOC ((gpio_t *)0x40020800u)
#define USART1 ((usart_t *)0x40011000u)
#define SPI1 ((spi_t *)0x40013000u)
#define SPI2 ((spi_t *)0x40003800u)
#define FLASH ((flash_t *)0x40023C00u)
#define PWR ((pwr_t *)0x40007000u)
#define ADC1 ((adc_t *)0x40012000u)
#define ADC_COMMON ((adc_common_t *)0x40012300u)
#define IWDG ((iwdg_t *)0x40003000u)
#define SYSTICK ((systick_t *)0xE000E010u)
#define SCB_ICSR (*(REG *)0xE000ED04u)
#define SCB_VTOR (*(volatile vtor_t *)0xE000ED08u)
#define SCB_AIRCR (*(REG *)0xE000ED0Cu)
#define SCB_CPACR (*(REG *)0xE000ED88u)
#define DBGMCU_APB1_FZ (*(REG *)0xE0042008u)
#define NVIC_ISER ((REG *)0xE000E100u)
#define NVIC_ICER ((REG *)0xE000E180u)
#define NVIC_IPR ((volatile uint8_t *)0xE000E400u)
/* 96-bit unique device id (§39.1) and the factory VREFINT reading at VDDA = 3.3 V (DS8626). */
#define UID_BASE ((const volatile uint8_t *)0x1FFF7A10u)
#define VREFINT_CAL (*(const volatile uint16_t *)0x1FFF7A2Au)
#define FLASH_SLOT_BASE(slot) (0x080C0000u + 0x20000u * (uint32_t)(slot))
#define HW_POLL() ((void)0)
/* Copied to SRAM by Reset_Handler with .data (ld/sections.ld); called through a long branch. */
#define RAMFUNC __attribute__((section(".ramfunc"), noinline, long_call))
static inline void flash_read_bytes(void *dst, uintptr_t addr, size_t n) { memcpy(dst, (const void *)addr, n); }
static inline void cpu_irq_enable(void) { __asm volatile("cpsie i" ::: "memory"); }
static inline void cpu_wfi(void) { __asm volatile("wfi"); }
static inline void cpu_dsb(void) { __asm volatile("dsb" ::: "memory"); }
static inline void cpu_isb(void) { __asm volatile("isb" ::: "memory"); }
#endif

/* A write the peripheral acts on before the next one (key sequences, reset pulses): on the
 * chip a plain store; the register-file model looks at each. */
static inline void hw_write(REG *reg, uint32_t value) {
    *reg = value;
    HW_POLL();
}

static inline void nvic_enable(unsigned irq, uint8_t priority) {
    NVIC_IPR[irq] = priority;
    NVIC_ISER[irq / 32] = 1u << (irq % 32);
}

/* Hold an interrupt off and let it in again (write-one registers: no read-modify-write). A held
 * interrupt stays pending and is taken once let in. */
static inline void nvic_hold(unsigned irq) { NVIC_ICER[irq / 32] = 1u << (irq % 32); }
static inline void nvic_release(unsigned irq) { NVIC_ISER[irq / 32] = 1u << (irq % 32); }

/* Set two-bit fields (MODER, OSPEEDR, PUPDR) of the pins in `pins` to `value`. */
static inline uint32_t gpio_field2(uint32_t reg, uint32_t pins, uint32_t value) {
    for (unsigned p = 0; p < 16; p++)
        if (pins & (1u << p)) reg = (reg & ~(3u << (2 * p))) | (value << (2 * p));
    return reg;
}

#endif
